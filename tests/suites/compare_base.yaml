# `trajbench compare` end to end (the README's example; tests/harness_test.sh
# on a part of it): Ipopt on Hermite-Simpson over the quick set, 5
# repetitions, twice: `ipopt`, and `ipopt-same` (the same solver with
# Ipopt's default mu_init made explicit, so a key of its own) as the
# control. compare_slow.yaml is the same matrix with `ipopt` running its
# first-order derivative checker before it solves (derivative_test), which
# slows its cells and changes no result; `ipopt-same` is unchanged.
name: compare-base
problems:
  - set: quick
transcriptions: [hermite-simpson]
solvers:
  - {name: ipopt, label: ipopt}
  - {name: ipopt, label: ipopt-same, options: {mu_init: 0.1}}
repetitions: 5
