name: classic
description: >-
  The classic references of problems/README.md (sections C1, D1-D3, 4-7,
  12-14, 16a), at their default grids, with the sourced parameter variants.
problems:
  - problem: double-integrator
    intervals: 20
  - problem: double-integrator
    intervals: 20
    params: {duration: 2.0}           # J* = 1.5 (CTDirect minenergy, T = 2)
  - problem: double-integrator-mintime
    intervals: 20
  - problem: lqr-scalar
    intervals: 20
  - problem: bryson-denham
    intervals: 30
  - problem: brachistochrone
    intervals: 20
  - problem: brachistochrone
    intervals: 20
    params: {version: psopt}          # PSOPT brac1, tf* = 0.824759143157
  - problem: zermelo
    intervals: 40
  - problem: van-der-pol
    intervals: 40
  - problem: goddard-rocket
    intervals: 100
  - problem: cartpole
    intervals: 50
  - problem: pendulum-swingup
    intervals: 40
  - problem: acrobot-swingup
    intervals: 160
  - problem: dubins-car
    intervals: 40
  - problem: dubins-car
    intervals: 40
    params: {target: uturn}           # tf* = pi + 2
