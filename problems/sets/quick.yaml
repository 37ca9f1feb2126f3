# The quick set: small problems that every method should solve in well under
# a second each; the default suite and CI run it.
name: quick
description: small, fast problems with known references
problems:
  - problem: double-integrator
    intervals: 20
  - problem: cartpole
    intervals: 50
