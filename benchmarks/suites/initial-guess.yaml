# The initial-guess study (issue 6; README, "Initial guesses"): each
# obstacle problem with Hermite-Simpson and trapezoidal direct transcription
# and Ipopt, from the straight line (`linear`) and from both OMPL
# initializers, over 20 seeds. A seed changes only the OMPL planners' guess
# (their `seed` option); `linear` is deterministic, so its 20 runs repeat
# one guess and measure timing noise.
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
limits:
  time: 120
  memory_mb: 4096
tolerances:
  optimality: 1.0e-8
  feasibility: 1.0e-9
  max_iterations: 3000
