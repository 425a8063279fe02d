# corpus: a tab as indentation
sim:
	time_step: 0.001
