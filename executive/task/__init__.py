"""The task file: strict YAML → frozen, validated specs (:class:`TaskSpec` and its sections)."""

from executive.task.spec import STEP_NAMES, PolicySpec, SafetySpec, StepSpec, TaskSpec, load_task

__all__ = ["STEP_NAMES", "PolicySpec", "SafetySpec", "StepSpec", "TaskSpec", "load_task"]
