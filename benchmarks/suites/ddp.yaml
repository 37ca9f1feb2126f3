# The DDP family against the interior points and newton on multiple
# shooting RK4 (issue table of plugins/solvers/ddp/README.md): cart-pole
# (terminal equality through the augmented Lagrangian), pendulum swing-up,
# acrobot swing-up and the arm toss at N = 50, 100 and 200, one repetition.
# Run it with --jobs 1, so that the timings are not shared:
#   build/bin/trajbench run benchmarks/suites/ddp.yaml --jobs 1 --db build/ddp.db
#   build/bin/trajbench report build/ddp.db
name: ddp
description: fddp, stagewise-ip, ipopt and newton on multiple shooting
problems:
  - problem: cartpole
  - problem: pendulum-swingup
  - problem: acrobot-swingup
  - problem: arm-toss
transcriptions:
  - {name: multiple-shooting, label: multiple-shooting-rk4, options: {integrator: rk4}}
solvers:
  - fddp
  - {name: fddp, label: fddp-gauss-newton, options: {hessian: gauss-newton}}
  - stagewise-ip
  - ipopt
  - newton
grids: [50, 100, 200]
limits: {time: 120, memory_mb: 4096}
