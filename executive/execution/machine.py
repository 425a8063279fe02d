"""The hierarchical, outcome-driven state machine the task executive runs.

A task is a :class:`Sequence` of steps, a step a :class:`Sequence` of sub-states, and a
:class:`Leaf` does the work: :meth:`Leaf.run` runs to completion (the simulator loop lives
inside leaves, not here) and returns an :class:`~executive.outcome.Outcome`. Containers are
states too, so they nest to any depth. Each child's outcome selects the next child: by
default success goes on to the next child and a failure ends the container with that very
outcome; a small table may send a given ``(child, reason)`` elsewhere (``close`` missed →
``regrasp``), and a :class:`Retry` policy re-runs a container from its first child.
:func:`run` walks the tree and returns a :class:`Trace`, one :class:`Record` per state
entered or skipped, timed by the clock the caller passes (simulated time in the executive).

Interrupts: a ``KeyboardInterrupt`` raised inside a state is not re-raised. It unwinds the
tree, every open state is recorded as :attr:`Reason.INTERRUPTED` (its ``on_exit`` still
runs, to bring things to rest) and every child not reached as :attr:`Reason.SKIPPED`;
:func:`run` then returns the trace, whose outcome is INTERRUPTED, so that the CLI can write
its report and exit with code 1. Any other exception is a fault and propagates unchanged.

Why not python-statemachine: 3.2 was tried on one step (approach → close, missed → regrasp).
Its compound states work, but every default edge ("ok → next", "failure → end") must be
written out as a guarded transition, outcomes must travel through ``done.state`` events,
retries become counters in guards, and machines are classes declared at import time rather
than built from a task file. It also turns an exception raised in a callback into an
``error.execution`` event by default, so in the trial a simulator fault vanished silently.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Generic, TypeAlias, TypeVar

from executive.outcome import Outcome, Reason
from executive.execution.states import (
    Abort,
    FailurePolicy,
    Leaf,
    MachineDefinitionError,
    Retry,
    Sequence,
    State,
)

__all__ = [
    "MachineDefinitionError",
    "State",
    "Leaf",
    "Sequence",
    "Abort",
    "Retry",
    "FailurePolicy",
    "Record",
    "Entered",
    "Exited",
    "Event",
    "Trace",
    "Clock",
    "OnTransition",
    "run",
]

C = TypeVar("C")  #: the context every state receives


# --- the record -----------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Record:
    """What happened to one state on one entry, or that it was skipped.

    Attributes:
        path: the state's names from the root, joined by ``/`` (``task/grasp_vessel/close``).
        outcome: how it ended; SKIPPED if it was never entered this time.
        t_start: clock reading when it was entered (s); for a skip, when it was skipped.
        t_end: clock reading after its ``on_exit`` (s); equal to ``t_start`` for a skip.
        attempt: 1 the first time this path is entered or skipped in the run, then 2, 3 …
        origin: the path of the state the outcome comes from: ``path`` itself for a leaf
            and for a success; the failed (or interrupted) leaf for a container's failure;
            for a skip, the state whose failure kept this one from being reached.
    """

    path: str
    outcome: Outcome
    t_start: float
    t_end: float
    attempt: int
    origin: str


@dataclass(frozen=True, slots=True)
class Entered:
    """Progress event: the state at ``path`` was entered (before its ``on_enter``)."""

    attempt: int
    t: float  #: clock reading (s)


@dataclass(frozen=True, slots=True)
class Exited:
    """Progress event: the state at ``path`` ended, or was skipped (then with no Entered)."""

    record: Record


Event: TypeAlias = Entered | Exited
Clock: TypeAlias = Callable[[], float]  #: returns the current time (s)
OnTransition: TypeAlias = Callable[[str, Event], None]  #: called with (path, event)


@dataclass(frozen=True, slots=True)
class Trace:
    """Everything a run did: one record per entry or skip, in the order states were entered.

    The first record is the root's, so a parent's record comes before its children's.
    """

    records: tuple[Record, ...]

    @property
    def root(self) -> Record:
        """The root state's record (its last attempt, if the root itself was retried)."""
        root_path = self.records[0].path
        return [r for r in self.records if r.path == root_path][-1]

    @property
    def outcome(self) -> Outcome:
        """How the run ended."""
        return self.root.outcome

    @property
    def origin(self) -> str:
        """The path of the state whose outcome ended the run (the root's on success)."""
        return self.root.origin


# --- running ------------------------------------------------------------------------------


def run(root: State[C], ctx: C, *, clock: Clock, on_transition: OnTransition | None = None) -> Trace:
    """Run ``root`` to its end and return the trace.

    Args:
        root: the task, usually a :class:`Sequence`; its name starts every path.
        ctx: passed to every state's hooks and ``run``.
        clock: read at every entry and exit (s); the executive passes simulated time.
        on_transition: called as ``on_transition(path, event)`` for live progress.

    Returns the trace; its outcome is INTERRUPTED after Ctrl-C (see the module docstring).
    Raises what a state raises other than ``KeyboardInterrupt`` (a fault), ``TypeError``
    or ``ValueError`` when a leaf breaks its contract, and :class:`MachineDefinitionError`
    when ``root`` is not a Leaf or a Sequence.
    """
    if not isinstance(root, (Leaf, Sequence)):
        raise MachineDefinitionError(f"root {root!r} is neither a Leaf nor a Sequence")
    runner = _Runner(ctx, clock, on_transition)
    try:
        runner.execute(root, root.name)
    except KeyboardInterrupt:
        if not runner.slots:  # interrupted before the root was even entered: nothing to report
            raise
        runner.seal()
    return Trace(tuple(slot for slot in runner.slots if isinstance(slot, Record)))


@dataclass(frozen=True, slots=True)
class _Result:
    outcome: Outcome
    origin: str


@dataclass(frozen=True, slots=True)
class _Open:
    """A record slot reserved on entry, so that records stay in entry order."""

    path: str
    attempt: int
    t_start: float


class _Runner(Generic[C]):
    """One run's bookkeeping: the clock, the record slots, the entry counts."""

    def __init__(self, ctx: C, clock: Clock, on_transition: OnTransition | None) -> None:
        self._ctx = ctx
        self._clock = clock
        self._notify: OnTransition = on_transition or (lambda path, event: None)
        self.slots: list[Record | _Open] = []
        self._entries: Counter[str] = Counter()
        self._interrupt: _Result | None = None

    def execute(self, state: State[C], path: str) -> _Result:
        """One entry of ``state``, with the retries its policy allows."""
        result = self._attempt(state, path, None, 0)
        if isinstance(state, Sequence) and isinstance(state.policy, Retry):
            retry = 0
            while retry < state.policy.times and state.policy.covers(result.outcome.reason):
                retry += 1
                result = self._attempt(state, path, result.outcome, retry)
        return result

    def _attempt(self, state: State[C], path: str, failure: Outcome | None, retry: int) -> _Result:
        t_start = self._clock()
        self._entries[path] += 1
        slot = len(self.slots)
        self.slots.append(_Open(path, self._entries[path], t_start))
        try:
            self._notify(path, Entered(self._entries[path], t_start))
            prepared = None
            if isinstance(state, Sequence) and failure is not None:
                prepared = state.on_retry(self._ctx, failure, retry)
                if prepared is not None and not isinstance(prepared, Outcome):
                    raise TypeError(f"{path}: on_retry() returned {prepared!r}, not an Outcome or None")
            state.on_enter(self._ctx)
            if isinstance(state, Sequence) and prepared is not None and not prepared.success:
                result = self._fail(state, path, set(), "on_retry", _Result(prepared, path))
            elif isinstance(state, Sequence):
                result = self._walk(state, path)
            else:
                assert isinstance(state, Leaf)
                result = self._run_leaf(state, path)
        except KeyboardInterrupt:
            self._close(state, slot, self._interrupted(path))
            raise
        return self._close(state, slot, result)

    def _close(self, state: State[C], slot: int, result: _Result) -> _Result:
        state.on_exit(self._ctx, result.outcome)
        opened = self.slots[slot]
        assert isinstance(opened, _Open)
        t_end = self._clock()
        record = Record(opened.path, result.outcome, opened.t_start, t_end, opened.attempt, result.origin)
        self.slots[slot] = record
        self._notify(record.path, Exited(record))
        return result

    def _run_leaf(self, leaf: Leaf[C], path: str) -> _Result:
        outcome = leaf.run(self._ctx)
        if not isinstance(outcome, Outcome):
            raise TypeError(f"{path}: run() returned {outcome!r}, not an Outcome")
        if outcome.reason is Reason.SKIPPED:
            raise ValueError(f"{path}: run() returned {Reason.SKIPPED}, which only the machine assigns")
        if outcome.reason is Reason.INTERRUPTED:
            self._interrupt = self._interrupt or _Result(outcome, path)
            raise KeyboardInterrupt
        return _Result(outcome, path)

    def _walk(self, seq: Sequence[C], path: str) -> _Result:
        """One attempt over the children of ``seq``."""
        done: set[str] = set()  # children entered or skipped in this attempt
        visits: Counter[str] = Counter()
        last_failure: tuple[str, _Result] | None = None
        current = ""
        index = 0
        try:
            while True:
                child = seq.children[index]
                if visits[child.name] == seq.max_visits:
                    # an all-OK loop is rejected at construction, so a loop passed a failure
                    assert last_failure is not None
                    name, failed = last_failure
                    gave_up = f"(gave up: {child.name} entered {seq.max_visits} times)"
                    outcome = replace(failed.outcome, detail=f"{failed.outcome.detail} {gave_up}".lstrip())
                    return self._fail(seq, path, done, name, _Result(outcome, failed.origin))
                visits[child.name] += 1
                done.add(child.name)
                current = child.name
                result = self.execute(child, f"{path}/{child.name}")
                target = seq.transitions.get((child.name, result.outcome.reason))
                if not result.outcome.success:
                    last_failure = (child.name, result)
                if target is not None:
                    index = seq.index(target)
                elif not result.outcome.success:
                    return self._fail(seq, path, done, child.name, result)
                elif index + 1 < len(seq.children):
                    index += 1
                else:
                    return _Result(Outcome.ok(), path)
        except KeyboardInterrupt:
            interrupt = self._interrupted(path)
            detail = f"not reached: {current} interrupted" if current else "not reached: interrupted"
            self._skip(seq, path, done, detail, interrupt.origin)
            raise

    def _fail(self, seq: Sequence[C], path: str, done: set[str], name: str, failed: _Result) -> _Result:
        """End the attempt with ``failed`` (from child ``name``), skipping what was not reached."""
        self._skip(seq, path, done, f"not reached: {name} failed ({failed.outcome.reason})", failed.origin)
        return failed

    def _skip(self, seq: Sequence[C], path: str, done: set[str], detail: str, origin: str) -> None:
        for child in seq.children:
            if child.name in done:
                continue
            done.add(child.name)
            child_path = f"{path}/{child.name}"
            self._entries[child_path] += 1
            t = self._clock()
            attempt = self._entries[child_path]
            record = Record(child_path, Outcome(Reason.SKIPPED, detail), t, t, attempt, origin)
            self.slots.append(record)
            self._notify(child_path, Exited(record))

    def _interrupted(self, path: str) -> _Result:
        """The run's one interrupt; the innermost state to see it is its origin."""
        if self._interrupt is None:
            t = self._clock()
            outcome = Outcome(Reason.INTERRUPTED, f"interrupted by the user at t = {t:.3f} s")
            self._interrupt = _Result(outcome, path)
        return self._interrupt

    def seal(self) -> None:
        """Close slots a second Ctrl-C left open (one raised inside an ``on_exit``, say)."""
        interrupt = self._interrupted(self.slots[0].path)
        t_end = self._clock()
        for i, slot in enumerate(self.slots):
            if isinstance(slot, _Open):
                outcome, origin = interrupt.outcome, interrupt.origin
                self.slots[i] = Record(slot.path, outcome, slot.t_start, t_end, slot.attempt, origin)

