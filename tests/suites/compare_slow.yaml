# The slowed side of compare_base.yaml: the same matrix, with `ipopt`
# running Ipopt's first-order derivative checker first.
name: compare-slow
problems:
  - set: quick
transcriptions: [hermite-simpson]
solvers:
  - {name: ipopt, label: ipopt, options: {derivative_test: first-order}}
  - {name: ipopt, label: ipopt-same, options: {mu_init: 0.1}}
repetitions: 5
