# corpus: null as a key
sim:
  ~: 0.001
