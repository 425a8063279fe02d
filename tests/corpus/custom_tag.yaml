# corpus: an application tag
seed: !seed 7
