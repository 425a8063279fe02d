# corpus: an alias inside its own anchor
sim: &a
  x: *a
