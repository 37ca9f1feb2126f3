# Ten runs that fail or misbehave in nine ways (NaN twice: from the
# dynamics, and from a solver that claims success; a solver that prints a
# result-shaped line; one that exits; one that leaves a daemon; one whose
# point has the wrong length; memory exhausted through new and through an
# unchecked malloc), beside one that succeeds: the runner must
# record a row for each with the right status and finish the others. The
# memory limit is small: Ipopt must solve under it whatever BLAS the
# machine has (threads pinned to one).
name: faults
problems:
  - problem: double-integrator
    intervals: 10
  - problem: nan-dynamics
transcriptions: [hermite-simpson]
solvers: [ipopt, segfault-solver, hang-solver, hog-solver, c-hog-solver, nan-solver,
          chatty-solver, exit-solver, daemon-solver, short-solver]
grids: [10]
exclude:
  - {problem: nan-dynamics, solver: "*-solver"}
limits: {time: 2, grace: 1, memory_mb: 200}
