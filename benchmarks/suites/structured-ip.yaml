# stagewise-ip against ipopt on the same NLPs: cart-pole with
# Hermite-Simpson and multiple shooting RK4 at N = 100, 400 and 1600, five
# repetitions, repetition-major (so that the two solvers' runs alternate).
# Run it with --jobs 1: one worker, so that the timings are not shared.
#   build/bin/trajbench run benchmarks/suites/structured-ip.yaml --jobs 1 --db build/structured-ip.db
name: structured-ip
description: stagewise-ip and ipopt side by side on cart-pole
problems:
  - problem: cartpole
transcriptions:
  - hermite-simpson
  - {name: multiple-shooting, label: multiple-shooting-rk4, options: {integrator: rk4}}
solvers: [ipopt, stagewise-ip]
grids: [100, 400, 1600]
repetitions: 5
limits: {time: 120, memory_mb: 4096}
