# corpus: the same anchor twice
a: &x 1
b: &x 2
