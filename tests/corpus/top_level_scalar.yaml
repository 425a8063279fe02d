# corpus: a scalar at the top
open_window
