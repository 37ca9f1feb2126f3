# The initial-guess study (issue 6; README, "Initial guesses"): each
# obstacle problem with Hermite-Simpson and trapezoidal direct transcription
# and Ipopt, from the straight line (`linear`) and from both OMPL
# initializers, over 20 seeds. A seed changes only the OMPL planners' guess
# (their `seed` option); `linear` is deterministic (its guess and Ipopt's
# path do not depend on the seed), so it runs once, at seed 0, and that run
# stands for all 20.
#   build/bin/trajbench run benchmarks/suites/initial-guess.yaml \
#     --db build/initial-guess.db --jobs 2
#   build/bin/trajbench report build/initial-guess.db
name: initial-guess
description: obstacle problems from the straight line and from OMPL's planners
problems:
  - problem: car-maze
    intervals: 80
  - problem: point-mass-forest
    intervals: 50
  - problem: arm-obstacle
    intervals: 50
transcriptions:
  - hermite-simpson
  - {name: direct-transcription, label: trapezoid, options: {rule: trapezoid}}
solvers: [ipopt]
initializers:
  - linear
  - {name: ompl-geometric, options: {time: 2}}
  - {name: ompl-control, options: {time: 10, iterations: 20000}}
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
exclude:
  - {initializer: linear, seed: "[1-9]*"}
limits:
  time: 120
  memory_mb: 4096
tolerances:
  optimality: 1.0e-8
  feasibility: 1.0e-9
  max_iterations: 3000
