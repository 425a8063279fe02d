# corpus: a << merge
base: &b {time_step: 0.001}
sim:
  <<: *b
