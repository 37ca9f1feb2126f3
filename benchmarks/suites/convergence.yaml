# Error against N: every transcription with Ipopt on the quick set, on a
# doubling grid. `scripts/plot` draws results/plots/convergence_*.
name: convergence
description: error against N per transcription, quick set
problems:
  - set: quick
transcriptions: all
solvers: [ipopt]
grids: [10, 20, 40, 80]
limits: {time: 60, memory_mb: 4096}
