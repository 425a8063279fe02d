# corpus: a dedent to no parent
sim:
  time_step: 0.001
 gravity: 9.81
