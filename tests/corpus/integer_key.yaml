# corpus: a number as a key
sim:
  1: 0.001
