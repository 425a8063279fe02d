# corpus: PyYAML's code-execution tag
seed: !!python/object:os.system echo
