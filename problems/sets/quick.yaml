name: quick
description: >-
  Small, fast problems with analytic or well-converged references, for CI:
  a few seconds in total with hermite-simpson and ipopt.
problems:
  - problem: double-integrator
    intervals: 20
  - problem: double-integrator-mintime
    intervals: 20
  - problem: lqr-scalar
    intervals: 20
  - problem: bryson-denham
    intervals: 30
  - problem: brachistochrone
    intervals: 20
  - problem: van-der-pol
    intervals: 40
  - problem: pendulum-swingup
    intervals: 40
  - problem: dubins-car
    intervals: 40
