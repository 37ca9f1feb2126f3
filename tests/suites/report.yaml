# The publishable outputs' tests (tests/report_outputs_test.sh): three
# problems, two transcriptions, three solvers, three grids. fddp is skipped
# on Hermite-Simpson (no dynamics rows) and stagewise-ip fails on multiple
# shooting's brachistochrone, so the outputs show skipped and failed runs.
name: report
problems:
  - problem: double-integrator
  - problem: cartpole
  - problem: brachistochrone
transcriptions: [hermite-simpson, multiple-shooting]
solvers: [ipopt, stagewise-ip, fddp]
grids: [10, 20, 40]
limits: {time: 30}
