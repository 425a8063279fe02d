"""Execution: the state machine, the steps, the episode and its motion primitives, the monitors,
the runner, results and reports, and compare mode (and campaigns) on top."""
