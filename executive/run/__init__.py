"""Running tasks: the state machine, the steps, the episode and its one control loop, monitors,
the runner, results and reports, and compare mode (and campaigns) on top."""
