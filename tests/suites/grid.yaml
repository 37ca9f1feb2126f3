# Ten quick cells for the durability, resume and shard tests.
name: grid
problems:
  - problem: double-integrator
  - problem: cartpole
    intervals: [20, 30]
transcriptions: [hermite-simpson]
solvers: [ipopt]
grids: [5, 10, 15, 20, 25, 30, 35, 40]
limits: {time: 30}
