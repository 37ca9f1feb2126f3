# Versioned run keys: run with tests' versioned_v1/ plugin directory, then
# --resume with versioned_v2/ (the same solver rebuilt as version 2.0): the
# second run must rerun exactly the versioned-solver cells.
name: versioned
problems:
  - problem: double-integrator
    intervals: 10
  - problem: lqr-scalar
    intervals: 10
transcriptions: [hermite-simpson]
solvers: [ipopt, versioned-solver]
