# Five runs that fail in four ways (NaN twice: from the dynamics, and from
# a solver that claims success), beside two that succeed: the runner must
# record a row for each with the right status and finish the others.
name: faults
problems:
  - problem: double-integrator
    intervals: 10
  - problem: nan-dynamics
transcriptions: [hermite-simpson]
solvers: [ipopt, segfault-solver, hang-solver, hog-solver, nan-solver]
grids: [10]
exclude:
  - {problem: nan-dynamics, solver: "*-solver"}
limits: {time: 2, grace: 1, memory_mb: 200}
