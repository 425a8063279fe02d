"""The outcome-driven state machine, over scripted fake leaves and a fake clock (no simulator)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import pytest

from executive.errors import ExecutiveError, SpecError
from executive.execution.machine import (
    Entered,
    Event,
    Exited,
    Leaf,
    MachineDefinitionError,
    Record,
    Retry,
    Sequence,
    Trace,
    run,
)
from executive.outcome import Outcome, Reason

OK = Outcome.ok()
MISSED = Outcome.fail(Reason.GRASP_MISSED, "pads 4.1 mm apart with no object between")
STUCK = Outcome.fail(Reason.WINDOW_STUCK, "sash moved 0.02 m of 0.30 m")


# --- fakes --------------------------------------------------------------------------------


class FakeClock:
    """Simulated time that only leaves advance, so every reading the machine takes is exact."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


@dataclass
class Ctx:
    clock: FakeClock = field(default_factory=FakeClock)
    log: list[str] = field(default_factory=list)


class Scripted(Leaf[Ctx]):
    """Plays back one scripted outcome (or exception) per entry; the last one repeats."""

    def __init__(self, name: str, *script: Outcome | BaseException, duration: float = 1.0) -> None:
        super().__init__(name)
        self.script: list[Outcome | BaseException] = list(script) or [OK]
        self.duration = duration
        self.exits: list[Outcome] = []

    def on_enter(self, ctx: Ctx) -> None:
        ctx.log.append(f"enter {self.name}")

    def run(self, ctx: Ctx) -> Outcome:
        ctx.log.append(f"run {self.name}")
        ctx.clock.now += self.duration
        step = self.script.pop(0) if len(self.script) > 1 else self.script[0]
        if isinstance(step, BaseException):
            raise step
        return step

    def on_exit(self, ctx: Ctx, outcome: Outcome) -> None:
        ctx.log.append(f"exit {self.name} {outcome.reason}")
        self.exits.append(outcome)


class Replanning(Sequence[Ctx]):
    """A container that logs its hooks, as the executive's replanning step would."""

    def __init__(self, name: str, children: list[Leaf[Ctx]], *, policy: Retry) -> None:
        super().__init__(name, children, policy=policy)
        self.retries: list[tuple[Outcome, int]] = []
        self.back_off: list[Outcome] = []  #: what on_retry returns, attempt by attempt (None when empty)

    def on_enter(self, ctx: Ctx) -> None:
        ctx.log.append(f"enter {self.name}")

    def on_retry(self, ctx: Ctx, failure: Outcome, retry: int) -> Outcome | None:
        ctx.log.append(f"retry {self.name} {retry}")
        self.retries.append((failure, retry))
        return self.back_off.pop(0) if self.back_off else None

    def on_exit(self, ctx: Ctx, outcome: Outcome) -> None:
        ctx.log.append(f"exit {self.name} {outcome.reason}")


def execute(root: Leaf[Ctx] | Sequence[Ctx], ctx: Ctx | None = None) -> tuple[Trace, Ctx]:
    ctx = ctx or Ctx()
    return run(root, ctx, clock=ctx.clock), ctx


def runs(ctx: Ctx) -> list[str]:
    return [line.removeprefix("run ") for line in ctx.log if line.startswith("run ")]


def table(trace: Trace) -> list[tuple[str, Reason, int]]:
    return [(r.path, r.outcome.reason, r.attempt) for r in trace.records]


def only(trace: Trace, path: str) -> Record:
    (record,) = [r for r in trace.records if r.path == path]
    return record


def grasp_task(close: Scripted) -> Sequence[Ctx]:
    """task → open_window, grasp_vessel → (approach, close_gripper, lift), place."""
    grasp = Sequence("grasp_vessel", [Scripted("approach"), close, Scripted("lift")])
    return Sequence("task", [Scripted("open_window"), grasp, Scripted("place")])


# --- sequencing ---------------------------------------------------------------------------


def test_children_run_in_order_and_the_container_succeeds_after_the_last() -> None:
    """With every child OK the default transition is 'next child', and OK after the last."""
    trace, ctx = execute(Sequence("task", [Scripted("a"), Scripted("b"), Scripted("c")]))
    assert runs(ctx) == ["a", "b", "c"]
    assert trace.outcome.reason is Reason.OK
    assert table(trace) == [
        ("task", Reason.OK, 1),
        ("task/a", Reason.OK, 1),
        ("task/b", Reason.OK, 1),
        ("task/c", Reason.OK, 1),
    ]


def test_nested_sequences_join_names_into_paths_with_the_parent_recorded_first() -> None:
    """Containers are states, so a step nests in a task and its sub-states are named by path."""
    trace, ctx = execute(grasp_task(Scripted("close_gripper")))
    assert [r.path for r in trace.records] == [
        "task",
        "task/open_window",
        "task/grasp_vessel",
        "task/grasp_vessel/approach",
        "task/grasp_vessel/close_gripper",
        "task/grasp_vessel/lift",
        "task/place",
    ]
    assert runs(ctx) == ["open_window", "approach", "close_gripper", "lift", "place"]


def test_a_failure_ends_every_container_with_the_childs_outcome_and_its_path() -> None:
    """A failure is data passed up unchanged, so the task reports the leaf's reason, detail and path."""
    trace, _ = execute(grasp_task(Scripted("close_gripper", MISSED)))
    assert trace.outcome is MISSED
    assert trace.origin == "task/grasp_vessel/close_gripper"
    assert only(trace, "task/grasp_vessel").outcome is MISSED
    assert only(trace, "task/grasp_vessel").origin == "task/grasp_vessel/close_gripper"


def test_children_after_a_failure_do_not_run_and_are_recorded_as_skipped() -> None:
    """Default policy is abort: nothing after the failed child runs, at any level."""
    trace, ctx = execute(grasp_task(Scripted("close_gripper", MISSED)))
    assert "lift" not in runs(ctx) and "place" not in runs(ctx)
    lift, place = only(trace, "task/grasp_vessel/lift"), only(trace, "task/place")
    assert lift.outcome.reason is Reason.SKIPPED and place.outcome.reason is Reason.SKIPPED
    assert lift.outcome.detail == "not reached: close_gripper failed (grasp_missed)"
    assert place.origin == "task/grasp_vessel/close_gripper"


def test_steps_never_reached_are_listed_as_skipped_in_the_task_record_with_the_cause() -> None:
    """A report must show every step, so each unreached step names the step that failed and why."""
    task = Sequence(
        "task", [Scripted("open_window", STUCK), Scripted("grasp_vessel"), Scripted("place_vessel")]
    )
    trace, ctx = execute(task)
    assert runs(ctx) == ["open_window"]
    assert trace.outcome is STUCK
    skipped = [(r.path, r.outcome.detail) for r in trace.records if r.outcome.reason is Reason.SKIPPED]
    assert skipped == [
        ("task/grasp_vessel", "not reached: open_window failed (window_stuck)"),
        ("task/place_vessel", "not reached: open_window failed (window_stuck)"),
    ]


# --- outcome-selected transitions -----------------------------------------------------------


def test_a_reason_mapped_in_the_table_selects_the_next_child() -> None:
    """(close_gripper, grasp_missed) → regrasp overrides 'failure ends the container'."""
    grasp = Sequence(
        "grasp_vessel",
        [Scripted("close_gripper", MISSED), Scripted("regrasp"), Scripted("lift")],
        transitions={("close_gripper", Reason.GRASP_MISSED): "regrasp"},
    )
    trace, ctx = execute(grasp)
    assert runs(ctx) == ["close_gripper", "regrasp", "lift"]
    assert trace.outcome.reason is Reason.OK


def test_a_mapped_ok_jumps_over_a_contingency_child_without_recording_it() -> None:
    """(close_gripper, ok) → lift skips regrasp, which a successful step does not list as skipped."""
    grasp = Sequence(
        "grasp_vessel",
        [Scripted("close_gripper"), Scripted("regrasp"), Scripted("lift")],
        transitions={("close_gripper", Reason.OK): "lift", ("close_gripper", Reason.GRASP_MISSED): "regrasp"},
    )
    trace, ctx = execute(grasp)
    assert runs(ctx) == ["close_gripper", "lift"]
    assert [r.path for r in trace.records] == [
        "grasp_vessel",
        "grasp_vessel/close_gripper",
        "grasp_vessel/lift",
    ]


def test_an_unmapped_reason_still_ends_the_container() -> None:
    """Only the listed (child, reason) pairs are redirected; a different failure aborts as usual."""
    lost = Outcome.fail(Reason.GRASP_LOST, "object left the pads 0.12 m above the rack")
    grasp = Sequence(
        "grasp_vessel",
        [Scripted("close_gripper", lost), Scripted("regrasp"), Scripted("lift")],
        transitions={("close_gripper", Reason.GRASP_MISSED): "regrasp"},
    )
    trace, ctx = execute(grasp)
    assert runs(ctx) == ["close_gripper"]
    assert trace.outcome is lost


def test_a_transition_back_reenters_a_child_with_the_next_attempt_number() -> None:
    """Looping back to close_gripper is a second entry of the same path, numbered 2."""
    grasp = Sequence(
        "grasp_vessel",
        [Scripted("close_gripper", MISSED, OK), Scripted("regrasp"), Scripted("lift")],
        transitions={
            ("close_gripper", Reason.GRASP_MISSED): "regrasp",
            ("regrasp", Reason.OK): "close_gripper",
            ("close_gripper", Reason.OK): "lift",
        },
    )
    trace, _ = execute(grasp)
    assert table(trace) == [
        ("grasp_vessel", Reason.OK, 1),
        ("grasp_vessel/close_gripper", Reason.GRASP_MISSED, 1),
        ("grasp_vessel/regrasp", Reason.OK, 1),
        ("grasp_vessel/close_gripper", Reason.OK, 2),
        ("grasp_vessel/lift", Reason.OK, 1),
    ]


def test_a_loop_through_the_table_is_bounded_by_max_visits_and_ends_with_the_last_failure() -> None:
    """A gripper that always misses must not loop forever: after max_visits entries the step gives up."""
    grasp = Sequence(
        "grasp_vessel",
        [Scripted("close_gripper", MISSED), Scripted("lift")],
        transitions={("close_gripper", Reason.GRASP_MISSED): "close_gripper"},
        max_visits=3,
    )
    trace, ctx = execute(grasp)
    assert runs(ctx) == ["close_gripper"] * 3
    assert trace.outcome.reason is Reason.GRASP_MISSED
    assert trace.outcome.detail == f"{MISSED.detail} (gave up: close_gripper entered 3 times)"
    assert only(trace, "grasp_vessel/lift").outcome.reason is Reason.SKIPPED


# --- failure policies -------------------------------------------------------------------------


def test_abort_is_the_default_policy() -> None:
    """Without a policy a failed container is entered once and its first child runs once."""
    trace, ctx = execute(grasp_task(Scripted("close_gripper", MISSED, OK)))
    assert runs(ctx).count("approach") == 1
    assert [r.attempt for r in trace.records if r.path == "task/grasp_vessel"] == [1]
    assert trace.outcome is MISSED


def test_retry_reruns_the_container_from_its_first_child_and_succeeds_on_the_second_attempt() -> None:
    """Retry(2) re-enters the step after a miss; the second close succeeds, so the step does too."""
    close = Scripted("close_gripper", MISSED, OK)
    grasp = Replanning("grasp_vessel", [Scripted("approach"), close, Scripted("lift")], policy=Retry(2))
    trace, ctx = execute(grasp)
    assert runs(ctx) == ["approach", "close_gripper", "approach", "close_gripper", "lift"]
    assert grasp.retries == [(MISSED, 1)]
    assert table(trace) == [
        ("grasp_vessel", Reason.GRASP_MISSED, 1),
        ("grasp_vessel/approach", Reason.OK, 1),
        ("grasp_vessel/close_gripper", Reason.GRASP_MISSED, 1),
        ("grasp_vessel/lift", Reason.SKIPPED, 1),
        ("grasp_vessel", Reason.OK, 2),
        ("grasp_vessel/approach", Reason.OK, 2),
        ("grasp_vessel/close_gripper", Reason.OK, 2),
        ("grasp_vessel/lift", Reason.OK, 2),
    ]
    assert trace.outcome.reason is Reason.OK


def test_retry_exhausted_returns_the_last_attempts_failure() -> None:
    """Retries are bounded: Retry(2) makes three attempts, then reports how the third one failed."""
    misses = [Outcome.fail(Reason.GRASP_MISSED, f"pads {gap} mm apart") for gap in (3, 2, 1)]
    grasp = Replanning("grasp_vessel", [Scripted("close_gripper", *misses)], policy=Retry(2))
    trace, ctx = execute(grasp)
    assert runs(ctx) == ["close_gripper"] * 3
    assert [retry for _, retry in grasp.retries] == [1, 2]
    assert trace.outcome is misses[2]
    assert [r.attempt for r in trace.records if r.path == "grasp_vessel"] == [1, 2, 3]


def test_retry_limited_to_some_reasons_leaves_other_failures_alone() -> None:
    """Retrying a stuck window cannot help a grasp, so Retry(reasons=...) only re-runs on those."""
    only_stuck = Retry(3, frozenset({Reason.WINDOW_STUCK}))
    grasp = Sequence("grasp_vessel", [Scripted("close_gripper", MISSED, OK)], policy=only_stuck)
    trace, ctx = execute(grasp)
    assert runs(ctx) == ["close_gripper"]
    assert trace.outcome is MISSED


# --- interrupts and faults --------------------------------------------------------------------


def test_ctrl_c_in_a_leaf_returns_interrupted_with_a_complete_record() -> None:
    """The CLI writes its report after Ctrl-C, so every state is closed: interrupted or skipped."""
    close = Scripted("close_gripper", KeyboardInterrupt(), duration=0.5)
    grasp = Sequence("grasp_vessel", [Scripted("approach"), close, Scripted("lift")], policy=Retry(3))
    trace, ctx = execute(Sequence("task", [Scripted("open_window"), grasp, Scripted("place")]))
    assert trace.outcome.reason is Reason.INTERRUPTED
    assert trace.outcome.detail == "interrupted by the user at t = 2.500 s"
    assert trace.origin == "task/grasp_vessel/close_gripper"
    assert runs(ctx) == ["open_window", "approach", "close_gripper"]
    assert close.exits == [trace.outcome]  # on_exit ran, to bring the arm to rest; no retry followed
    assert [(p, r) for p, r, _ in table(trace)] == [
        ("task", Reason.INTERRUPTED),
        ("task/open_window", Reason.OK),
        ("task/grasp_vessel", Reason.INTERRUPTED),
        ("task/grasp_vessel/approach", Reason.OK),
        ("task/grasp_vessel/close_gripper", Reason.INTERRUPTED),
        ("task/grasp_vessel/lift", Reason.SKIPPED),
        ("task/place", Reason.SKIPPED),
    ]
    assert only(trace, "task/place").outcome.detail == "not reached: grasp_vessel interrupted"


def test_a_leaf_that_returns_interrupted_ends_the_run_like_ctrl_c_and_keeps_its_detail() -> None:
    """A leaf may catch Ctrl-C to decelerate the arm; its INTERRUPTED outcome still ends the task."""
    stopped = Outcome(Reason.INTERRUPTED, "stopped after braking for 0.40 s")
    task = Sequence("task", [Scripted("move", stopped), Scripted("place")], policy=Retry(1))
    trace, ctx = execute(task)
    assert runs(ctx) == ["move"]
    assert trace.outcome is stopped
    assert only(trace, "task/place").outcome.reason is Reason.SKIPPED


def test_a_second_ctrl_c_inside_on_exit_still_leaves_every_entered_state_recorded() -> None:
    """Users press Ctrl-C twice; a state whose cleanup was cut short is still closed as interrupted."""

    class Impatient(Scripted):
        def on_exit(self, ctx: Ctx, outcome: Outcome) -> None:
            raise KeyboardInterrupt

    step = Sequence("step", [Impatient("move", KeyboardInterrupt()), Scripted("b")])
    trace, _ = execute(Sequence("task", [step]))
    assert all(isinstance(r, Record) for r in trace.records)
    assert [(p, r) for p, r, _ in table(trace)] == [
        ("task", Reason.INTERRUPTED),
        ("task/step", Reason.INTERRUPTED),
        ("task/step/move", Reason.INTERRUPTED),
        ("task/step/b", Reason.SKIPPED),
    ]


def test_a_fault_raised_by_a_leaf_propagates_unchanged() -> None:
    """Only expected failures are values; a simulator fault must not be swallowed by the machine."""
    boom = RuntimeError("physics server disconnected")
    with pytest.raises(RuntimeError) as raised:
        execute(Sequence("task", [Scripted("move", boom)]))
    assert raised.value is boom


@pytest.mark.parametrize(
    ("returned", "error"),
    [(None, TypeError), (Outcome(Reason.SKIPPED, "nothing to do"), ValueError)],
)
def test_a_leaf_returning_something_other_than_its_own_outcome_is_a_bug_that_raises(
    returned: object, error: type[Exception]
) -> None:
    """None is not an outcome, and SKIPPED is the machine's to assign; either is a programming error."""
    with pytest.raises(error, match="task/move"):
        execute(Sequence("task", [Scripted("move", returned)]))  # type: ignore[arg-type]


# --- clock, progress, hooks ------------------------------------------------------------------


def test_the_clock_passed_in_times_every_record() -> None:
    """Leaves advance simulated time; records read exactly that clock, never the wall clock."""
    task = Sequence(
        "task",
        [Scripted("a", duration=2.0), Scripted("b", duration=3.0), Scripted("c", STUCK, duration=0.5), Scripted("d")],
    )
    trace, _ = execute(task)
    assert [(r.path, r.t_start, r.t_end) for r in trace.records] == [
        ("task", 0.0, 5.5),
        ("task/a", 0.0, 2.0),
        ("task/b", 2.0, 5.0),
        ("task/c", 5.0, 5.5),
        ("task/d", 5.5, 5.5),  # skipped when c failed
    ]


def test_on_transition_reports_each_entry_and_exit_as_it_happens() -> None:
    """The CLI shows the live step and sub-state from these events, so their order must be the run's."""
    events: list[tuple[str, Event]] = []
    ctx = Ctx()
    task = grasp_task(Scripted("close_gripper", MISSED))
    trace = run(task, ctx, clock=ctx.clock, on_transition=lambda path, event: events.append((path, event)))
    kinds = [(p, "enter" if isinstance(e, Entered) else f"exit {e.record.outcome.reason}") for p, e in events]
    assert kinds == [
        ("task", "enter"),
        ("task/open_window", "enter"),
        ("task/open_window", "exit ok"),
        ("task/grasp_vessel", "enter"),
        ("task/grasp_vessel/approach", "enter"),
        ("task/grasp_vessel/approach", "exit ok"),
        ("task/grasp_vessel/close_gripper", "enter"),
        ("task/grasp_vessel/close_gripper", "exit grasp_missed"),
        ("task/grasp_vessel/lift", "exit skipped"),
        ("task/grasp_vessel", "exit grasp_missed"),
        ("task/place", "exit skipped"),
        ("task", "exit grasp_missed"),
    ]
    assert [e.record for _, e in events if isinstance(e, Exited)][-1] == trace.root


def test_hooks_run_enter_then_body_then_exit_and_on_retry_before_each_reentry() -> None:
    """on_retry replans from the failed attempt, so it must run before the next on_enter."""
    step = Replanning("step", [Scripted("move", MISSED, OK)], policy=Retry(1))
    _, ctx = execute(step)
    assert ctx.log == [
        "enter step",
        "enter move",
        "run move",
        "exit move grasp_missed",
        "exit step grasp_missed",
        "retry step 1",
        "enter step",
        "enter move",
        "run move",
        "exit move ok",
        "exit step ok",
    ]


def test_records_are_frozen() -> None:
    """A report is written from the record; nothing may change it after the run."""
    trace, _ = execute(Scripted("move"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        trace.records[0].t_end = 99.0  # type: ignore[misc]


# --- definition errors -------------------------------------------------------------------------


def _seq(**kwargs: object) -> Sequence[Ctx]:
    return Sequence("step", [Scripted("a"), Scripted("b")], **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: _seq(transitions={("nope", Reason.GRASP_MISSED): "b"}), "no child named 'nope'"),
        (lambda: _seq(transitions={("a", Reason.GRASP_MISSED): "nope"}), "no child named 'nope'"),
        (lambda: Sequence("step", [Scripted("a"), Scripted("a")]), r"duplicate child names \['a'\]"),
        (lambda: Sequence("step", []), "at least one child"),
        (lambda: Sequence("step", ["a"]), "neither a Leaf nor a Sequence"),  # type: ignore[list-item]
        (lambda: Scripted("grasp/close"), "without '/'"),
        (lambda: Scripted(""), "non-empty"),
        (lambda: _seq(transitions={("b", Reason.OK): "a"}), "loop forever: a → b → a"),
        (lambda: _seq(transitions={("a", Reason.INTERRUPTED): "b"}), "not a Reason a child can end with"),
        (lambda: _seq(transitions={("a", "grasp_missed"): "b"}), "not a Reason a child can end with"),
        (lambda: _seq(policy=Retry(0)), "must be an int ≥ 1"),
        (lambda: _seq(policy=Retry(2, frozenset({Reason.OK}))), "not failures a retry can handle"),
        (lambda: _seq(max_visits=0), "max_visits"),
    ],
)
def test_a_badly_built_machine_raises_a_definition_error_at_construction(build: object, message: str) -> None:
    """Mistakes in a machine's shape must surface when it is built, not halfway through a run."""
    with pytest.raises(MachineDefinitionError, match=message):
        build()  # type: ignore[operator]


def test_a_definition_error_is_a_value_error_under_the_fault_root_but_not_a_spec_error() -> None:
    """The CLI catches faults by their one root; SpecError is for task files and names file and key."""
    assert issubclass(MachineDefinitionError, ValueError)
    assert issubclass(MachineDefinitionError, ExecutiveError)
    assert not issubclass(MachineDefinitionError, SpecError)


def test_running_something_that_is_not_a_state_is_a_definition_error() -> None:
    """run() accepts only the two kinds of state the machine knows how to enter."""
    with pytest.raises(MachineDefinitionError, match="root"):
        run(object(), Ctx(), clock=FakeClock())  # type: ignore[arg-type]


def test_a_failed_retry_preparation_ends_that_attempt_with_its_outcome_and_skips_the_children() -> None:
    """A back-off that cannot move is the attempt's result: the step must not replan from a blocked pose."""
    step = Replanning("step", [Scripted("move", MISSED, OK), Scripted("lift")], policy=Retry(2))
    step.back_off = [Outcome.fail(Reason.IN_COLLISION, "back-off line collides at 12 mm")]
    trace, ctx = execute(Sequence("task", [step]))
    attempts = [r for r in trace.records if r.path == "task/step"]
    assert [r.outcome.reason for r in attempts] == [Reason.GRASP_MISSED, Reason.IN_COLLISION, Reason.OK]
    second = [r for r in trace.records if r.path.startswith("task/step/") and r.attempt == 2]
    assert [r.outcome.reason for r in second] == [Reason.SKIPPED, Reason.SKIPPED]
    assert runs(ctx) == ["move", "move", "lift"]  # attempt 2 ran nothing; attempt 3 retried from its back-off
