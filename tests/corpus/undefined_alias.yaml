# corpus: an alias never anchored
seed: *nothing
