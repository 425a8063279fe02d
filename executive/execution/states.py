"""The states of the hierarchical, outcome-driven state machine: leaves, sequences, failure policies.

A task is a :class:`Sequence` of steps, a step a :class:`Sequence` of sub-states, and a
:class:`Leaf` does the work. Containers are states too, so they nest to any depth. These
are definitions only; :func:`executive.execution.machine.run` walks them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Generic, TypeAlias, TypeVar

from executive.errors import ExecutiveError
from executive.outcome import Outcome, Reason

__all__ = ["MachineDefinitionError", "State", "Leaf", "Sequence", "Abort", "Retry", "FailurePolicy", "MACHINE_REASONS"]

C = TypeVar("C")  #: the context every state receives: the executive's world, model, spec …

#: Reasons only the machine assigns: no leaf returns SKIPPED, and neither can be handled
#: by a transition or retried (an interrupt always ends the run).
MACHINE_REASONS = frozenset({Reason.SKIPPED, Reason.INTERRUPTED})


class MachineDefinitionError(ExecutiveError, ValueError):
    """A machine is built wrong (bad name, duplicate child, unknown transition target …).

    Raised at construction, never while running; one line naming the container.
    """


# --- states ---------------------------------------------------------------------------


class State(Generic[C]):
    """Anything the machine can enter: a :class:`Leaf` or a :class:`Sequence`.

    On each entry the machine calls, in order: :meth:`on_enter`, then the state's body
    (:meth:`Leaf.run`, or a container's children), then :meth:`on_exit`. Both hooks do
    nothing by default.

    Attributes:
        name: unique among its siblings, non-empty, without ``/`` (the path separator).
    """

    def __init__(self, name: str) -> None:
        if not isinstance(name, str) or not name or "/" in name:
            raise MachineDefinitionError(f"state name {name!r}: must be a non-empty string without '/'")
        self.name = name

    def on_enter(self, ctx: C) -> None:
        """Runs on every entry (each retry attempt included), before the body runs."""

    def on_exit(self, ctx: C, outcome: Outcome) -> None:
        """Runs on every exit, after the body, with the outcome the state ends with.

        Also runs when the state is interrupted (``outcome.reason`` is INTERRUPTED), so it
        is the place to bring the arm to rest. Does not run when a fault propagates.
        """

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


class Leaf(State[C], ABC):
    """A state that does work: one required method, :meth:`run`."""

    @abstractmethod
    def run(self, ctx: C) -> Outcome:
        """Runs once per entry, between :meth:`on_enter` and :meth:`on_exit`, to completion.

        Returns the outcome: OK, or an expected failure with its reason. Never SKIPPED
        (only the machine assigns it). A leaf may catch Ctrl-C itself and return
        INTERRUPTED; the machine then treats it as an interrupt, keeping the detail.
        """


@dataclass(frozen=True, slots=True)
class Abort:
    """Failure policy (the default): a failure no transition handles ends the container."""


@dataclass(frozen=True, slots=True)
class Retry:
    """Failure policy: re-run the container from its first child up to ``times`` more times.

    Attributes:
        times: retries after the first attempt (≥ 1): at most ``times + 1`` attempts.
        reasons: the failures worth retrying; ``None`` retries any. Never an interrupt.
    """

    times: int
    reasons: frozenset[Reason] | None = None

    def __post_init__(self) -> None:
        if isinstance(self.times, bool) or not isinstance(self.times, int) or self.times < 1:
            raise MachineDefinitionError(
                f"Retry.times: {self.times!r} must be an int ≥ 1 (Abort() means no retry)"
            )
        if self.reasons is not None:
            reasons = frozenset(self.reasons)
            unfit = {Reason.OK, *MACHINE_REASONS}
            bad = sorted(str(r) for r in reasons if not isinstance(r, Reason) or r in unfit)
            if not reasons:
                raise MachineDefinitionError("Retry.reasons: empty; None retries any failure")
            if bad:
                raise MachineDefinitionError(f"Retry.reasons: {bad} are not failures a retry can handle")
            object.__setattr__(self, "reasons", reasons)

    def covers(self, reason: Reason) -> bool:
        """True when a container that ended with ``reason`` should be re-run."""
        if reason is Reason.OK or reason in MACHINE_REASONS:
            return False
        return self.reasons is None or reason in self.reasons


FailurePolicy: TypeAlias = Abort | Retry


class Sequence(State[C]):
    """A container: runs its children in order, each child's outcome choosing the next.

    After a child ends with reason ``r``: if ``(child.name, r)`` is in ``transitions`` the
    named child runs next (backwards too, and itself); otherwise OK goes to the next
    child, or ends the container with OK after the last one, and a failure ends the
    container with the child's outcome, unchanged. Children not entered in a failed or
    interrupted attempt are recorded as SKIPPED.

    Args:
        name: the container's name.
        children: the states, in order; names unique among them.
        transitions: ``{(child_name, reason): next_child_name}``, checked here.
        policy: :class:`Abort` (default) or :class:`Retry`.
        max_visits: how often one child may be entered per attempt; bounds loops made by
            transitions. Reaching it ends the container with the last failure seen.
    """

    def __init__(
        self,
        name: str,
        children: Iterable[State[C]],
        *,
        transitions: Mapping[tuple[str, Reason], str] | None = None,
        policy: FailurePolicy = Abort(),
        max_visits: int = 3,
    ) -> None:
        super().__init__(name)
        where = f"sequence {name!r}"
        self.children: tuple[State[C], ...] = tuple(children)
        if not self.children:
            raise MachineDefinitionError(f"{where}: needs at least one child")
        for child in self.children:
            if not isinstance(child, (Leaf, Sequence)):
                raise MachineDefinitionError(f"{where}: child {child!r} is neither a Leaf nor a Sequence")
        names = [child.name for child in self.children]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise MachineDefinitionError(f"{where}: duplicate child names {duplicates}")
        self._index: Mapping[str, int] = MappingProxyType({n: i for i, n in enumerate(names)})

        table = dict(transitions or {})
        for key, target in table.items():
            if not (isinstance(key, tuple) and len(key) == 2):
                raise MachineDefinitionError(f"{where}: transition key {key!r} must be (child_name, Reason)")
            source, reason = key
            edge = f"{where}: transition ({source!r}, {reason!s}) → {target!r}"
            children_are = f"(children: {', '.join(names)})"
            if source not in self._index:
                raise MachineDefinitionError(f"{edge}: no child named {source!r} {children_are}")
            if not isinstance(reason, Reason) or reason in MACHINE_REASONS:
                raise MachineDefinitionError(f"{edge}: {reason!r} is not a Reason a child can end with")
            if target not in self._index:
                raise MachineDefinitionError(f"{edge}: no child named {target!r} {children_are}")
        self.transitions: Mapping[tuple[str, Reason], str] = MappingProxyType(table)
        loop = _ok_loop(names, self.transitions)
        if loop:
            raise MachineDefinitionError(
                f"{where}: children that all succeed would loop forever: {' → '.join(loop)}"
            )

        if not isinstance(policy, (Abort, Retry)):
            raise MachineDefinitionError(f"{where}: policy {policy!r} must be Abort() or Retry(n)")
        self.policy: FailurePolicy = policy
        if isinstance(max_visits, bool) or not isinstance(max_visits, int) or max_visits < 1:
            raise MachineDefinitionError(f"{where}: max_visits {max_visits!r} must be an int ≥ 1")
        self.max_visits = max_visits

    def on_retry(self, ctx: C, failure: Outcome, retry: int) -> Outcome | None:
        """Runs at the start of each retry attempt (``retry`` = 1, 2 …), before :meth:`on_enter`.

        ``failure`` is how the previous attempt ended; ``ctx`` holds the current state of
        the world, so this is where the executive prepares the retry (backs off). Returns
        ``None`` (or OK) to go on; a failure ends this attempt at once with that outcome —
        its children are recorded as skipped — and counts as the attempt's result. Does
        nothing by default.
        """
        return None

    def index(self, name: str) -> int:
        """The position of the child called ``name``."""
        return self._index[name]


def _ok_loop(names: list[str], transitions: Mapping[tuple[str, Reason], str]) -> list[str]:
    """The names on a cycle that children which all succeed would follow forever, or []."""
    successor: dict[str, str | None] = {}
    for i, name in enumerate(names):
        default = names[i + 1] if i + 1 < len(names) else None
        successor[name] = transitions.get((name, Reason.OK), default)
    for start in names:
        seen: list[str] = []
        node: str | None = start
        while node is not None and node not in seen:
            seen.append(node)
            node = successor[node]
        if node is not None:
            return seen[seen.index(node):] + [node]
    return []


