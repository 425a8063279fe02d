"""Faults: the one exception root for what is *not* an expected outcome.

Expected failures (IK unreachable, no exact plan, grasp lost, spill risk, timeout …) are
values — see :mod:`executive.outcome`. Only faults raise: a malformed task file, a missing
asset, a simulator that went away. Definition errors and run-time faults are separate
classes so that the CLI can map the first to exit code 2.
"""

from __future__ import annotations

__all__ = ["ExecutiveError", "SpecError", "AssetError", "SimulatorError"]


class ExecutiveError(Exception):
    """Root of every fault this package raises."""


class SpecError(ExecutiveError):
    """A task definition is invalid. The message is one line: ``file: key.path: what is wrong``."""

    def __init__(self, source: str, path: str, message: str) -> None:
        self.source = source
        self.path = path
        self.message = message
        where = f"{source}: {path}: " if path else f"{source}: "
        super().__init__(where + message)


class AssetError(ExecutiveError):
    """A URDF or mesh the scene needs is missing or unreadable."""


class SimulatorError(ExecutiveError):
    """The physics client failed (disconnected, or returned an impossible state)."""
