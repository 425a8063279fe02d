# corpus: a boolean as a key
sim:
  true: 0.001
