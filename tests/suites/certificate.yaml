# The optimality certificate: a solver that only makes its starting point
# feasible and calls it solved (tests/plugins/feasibility_solver.cpp) beside
# Ipopt, on the quick set. Wherever its point is not Ipopt's optimum, the
# harness must record it uncertified (KKT stationarity), never a success;
# every cell Ipopt solves must stay a certified success.
name: certificate
problems:
  - set: quick
transcriptions: [hermite-simpson, multiple-shooting]
solvers: [ipopt, feasibility-solver]
limits: {time: 60}
