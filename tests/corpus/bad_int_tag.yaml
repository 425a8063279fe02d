# corpus: a tag its value does not fit
seed: !!int seven
