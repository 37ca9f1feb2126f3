name: all
description: >-
  Every problem of the library at its default grid, and every parameter
  variant that carries a reference.
problems:
  - problem: double-integrator
    intervals: 20
  - problem: double-integrator
    intervals: 20
    params: {duration: 2.0}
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
    params: {version: psopt}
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
  - problem: arm-toss
    intervals: 50
  - problem: arm-toss
    intervals: 50
    params: {mode: land}
  - problem: kinematic-car
    intervals: 50
  - problem: kinematic-car
    intervals: 100
    params: {steer_limit: 0.78539816339744831}
  - problem: dubins-car
    intervals: 40
  - problem: dubins-car
    intervals: 40
    params: {target: uturn}
  - problem: car-maze
    intervals: 80
  - problem: point-mass-forest
    intervals: 50
  - problem: arm-obstacle
    intervals: 50
  - problem: marionette
    intervals: 50
