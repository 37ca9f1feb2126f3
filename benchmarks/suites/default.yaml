# The default suite (scripts/quickstart, and CI through scripts/test): every
# transcription and every solver that is built, on the quick problem set,
# each problem at its set's grid, from the straight-line guess.
name: default
description: every transcription and solver on the quick set
problems:
  - set: quick
transcriptions: all
solvers: all
initializers: [linear]
limits:
  time: 60        # wall seconds per run, enforced by the runner
  memory_mb: 4096
tolerances:
  optimality: 1.0e-8
  feasibility: 1.0e-9
  objective: 1.0e-6   # relative objective drift the CI baseline accepts
