"""The episode: its random streams, its step primitives' bookkeeping, and the world it leaves."""

from __future__ import annotations

import numpy as np
import pytest

from executive.outcome import Outcome, Reason
from executive.execution.steps import vessel as vessel_steps
from executive.execution.episode import Episode, Streams
from executive.task.spec import load_task

from conftest import DEFAULT_TASK


def _noise_after(task, plans: int) -> np.ndarray:
    """Solve IK ``plans`` times (each draws an IK seed), then read the encoders once."""
    ep = Episode(task)
    try:
        for _ in range(plans):
            ep.reach(ep.geometry.handle(0.0))
        q, qd = ep.world.arm_state()
        return ep.plant.measure(q, qd)[0] - q
    finally:
        ep.close()


def test_planning_more_or_less_leaves_the_encoder_noise_sequence_unchanged():
    """One stream per consumer: with one shared generator, every IK seed drawn would shift the noise."""
    task = load_task(DEFAULT_TASK).updated({"plant.encoder_noise": 1e-3})
    assert np.array_equal(_noise_after(task, 0), _noise_after(task, 3))


def test_the_streams_of_one_seed_are_independent_and_reproducible():
    """Spawned children of one SeedSequence: same seed → same draws; the three streams differ from each other."""
    a, b = Streams.from_seed(11), Streams.from_seed(11)
    draws = [g.standard_normal(4) for g in (a.ik, a.planner, a.noise)]
    assert all(np.array_equal(x, g.standard_normal(4)) for x, g in zip(draws, (b.ik, b.planner, b.noise)))
    assert not np.allclose(draws[0], draws[1]) and not np.allclose(draws[1], draws[2])


class _FakeArm:
    def __init__(self) -> None:
        self.payload = "vessel"

    def set_payload(self, p) -> None:
        self.payload = p


class _StuckFingers:
    """An episode whose gripper cannot open (a fault in the servo): the release fails."""

    def __init__(self) -> None:
        self.vessel_in_hand = True
        self.arm = _FakeArm()
        self.judge = self

    def contacts_now(self, holding: bool):
        return (("held", "holder.holder"),)

    def gripper(self, opening: float, *, expect) -> Outcome:
        return Outcome.fail(Reason.TIMEOUT, "fingers did not move within 1.5 s")


def test_a_release_that_fails_keeps_the_vessel_in_hand():
    """If the fingers did not open, the vessel is still held: the monitors, the planner and the model keep it."""
    ep = _StuckFingers()
    out = vessel_steps.release_vessel(vessel_steps.IN_HOLDER)(ep)  # type: ignore[arg-type]
    assert out.reason is Reason.TIMEOUT
    assert ep.vessel_in_hand is True and ep.arm.payload == "vessel"


class _OpeningFingers(_StuckFingers):
    """An episode whose fingers open: it records what the release told the contact judge to expect."""

    def __init__(self) -> None:
        super().__init__()
        self.expected = ()

    def contacts_now(self, holding: bool):
        return ()  # the vessel hangs in the fingers just above its support, touching nothing else

    def gripper(self, opening: float, *, expect) -> Outcome:
        self.expected = tuple(expect)
        return Outcome.fail(Reason.TIMEOUT, "stop here: only the expectation is under test")


@pytest.mark.parametrize("onto", [vessel_steps.IN_HOLDER, vessel_steps.ON_FLOOR])
def test_a_release_expects_the_vessel_to_settle_on_its_support(onto):
    """The position set-down ends 0.5 mm above the support, so the opening fingers let the vessel drop onto it:
    that landing is the release's purpose, not an unplanned contact (it was judged a collision when the vessel
    touched nothing as the fingers began to open)."""
    ep = _OpeningFingers()
    vessel_steps.release_vessel(onto)(ep)  # type: ignore[arg-type]
    assert set(onto) <= set(ep.expected)


@pytest.mark.slow
def test_a_60_mm_beaker_is_set_down_in_its_holder_and_released():
    """A thinner, taller beaker than the default (radius 30 mm, 110 mm tall; its socket is sized from it): placed by
    the paper's position line and released, it stands seated in the holder. Before the release expected the
    vessel's support, this run ended in `collision` when the released vessel landed on the socket's floor."""
    from executive.execution.runner import run_task

    task = load_task(DEFAULT_TASK)
    v = task.scene.vessel
    task = task.updated({"steps": ["grasp_vessel", "place_in_holder"], "scene.station.sash.initial_opening": 0.25,
                         "scene.vessel.radius": 0.03, "scene.vessel.height": 0.11, "scene.vessel.fill_height": 0.06,
                         "scene.vessel.fill_mass": 0.2})  # the sash stands open: the steps that matter only
    assert task.scene.vessel.radius < v.radius and task.placement.strategy == "position"
    r = run_task(task, metrics=False, keep_log=False)
    assert r.success, [(s.name, s.detail) for s in r.steps if not s.success]
    assert [u.name for u in r.step("place_in_holder").substates][-1] == "verify_seated"


def test_a_goal_beyond_the_arms_reach_fails_the_early_ik_check_with_the_distance_left():
    """Each step solves its goal's IK before anything moves: unreachable is an outcome with the remaining mm.

    (A task whose vessel is out of reach no longer loads at all: the layout check refuses it.)
    """
    ep = Episode(load_task(DEFAULT_TASK))
    try:
        far = ep.geometry.vessel_grasp(np.array([1.9, 0.15, 0.76]))
        out = ep.reach(far)
    finally:
        ep.close()
    assert out.reason is Reason.IK_UNREACHABLE and "mm" in out.detail, out.detail


def test_an_episode_removes_its_scene_files_when_it_closes():
    """Each scene was written to its own /tmp directory and left there (88 kB each, two an episode): a campaign
    of a thousand episodes left 176 MB. The world's, the map's and the belief's files live and die with the episode."""
    ep = Episode(load_task(DEFAULT_TASK))
    try:
        layouts = [ep.world_layout, ep.layout]
        ep.belief.correct_base((0.002, 0.0, 0.0), 0.0)  # a corrected belief writes a scene of its own
        layouts.append(ep.layout)
        files = [b.urdf for lay in layouts for name, b in lay.bodies.items() if name != "robot"]
        assert len({f.parent for f in files}) >= 2  # the corrected belief is a scene of its own
        assert all(f.is_file() and ep.files in f.parents for f in files)
    finally:
        ep.close()
    assert not ep.files.exists() and not any(f.exists() for f in files)


def test_an_episode_never_closed_still_removes_its_scene_files_once_it_is_gone():
    """A script that forgets ``close()`` leaves nothing behind either: the files go with the episode object."""
    import gc

    ep = Episode(load_task(DEFAULT_TASK))
    files = ep.files
    assert any(files.rglob("*.urdf"))
    del ep
    gc.collect()
    assert not files.exists()


def test_a_transit_whose_timed_path_met_the_padding_is_planned_again_with_its_edges_checked_finer(monkeypatch):
    """The straight edge start → goal is tried first whatever the seed, so a retry at the same resolution returns the
    path that just failed (ECMS episode 28: both plans of return_home grazed the same 0.13 mm sliver of padding);
    the retry checks its edges RETRY_REFINE times finer."""
    from executive.execution import motions

    steps, calls = [], [0]
    real_planner, real_smooth = motions.Planner, motions.smooth

    class Recording(real_planner):
        def __init__(self, checker, planning, *, seed):
            steps.append(planning.max_point_step)
            super().__init__(checker, planning, seed=seed)

    def first_plan_fails(path, cfg, **kw):
        calls[0] += 1
        if calls[0] <= 2:  # blended, then stopping at every waypoint: both met the padding
            return Outcome.fail(Reason.TRAJECTORY_INVALID, "a timed sample met the padded model"), None
        return real_smooth(path, cfg, **kw)

    monkeypatch.setattr(motions, "Planner", Recording)
    monkeypatch.setattr(motions, "smooth", first_plan_fails)
    task = load_task(DEFAULT_TASK)
    ep = Episode(task)
    try:
        out = ep.transit(q_goal=np.array(task.scene.robot.home) + np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
    finally:
        ep.close()
    assert out.success, out.detail
    assert steps == [task.planning.max_point_step, task.planning.max_point_step / motions.RETRY_REFINE]


def test_after_a_drive_the_cell_is_widened_by_the_spread_but_never_around_where_the_arm_stands():
    """Until a look the planner keeps SPREAD_SIGMAS of the odometry's spread from the believed cell, capped by how
    far the arm stands clear of it: a margin it were already inside would make every plan invalid_start."""
    from executive.execution import episode as E

    task = load_task(DEFAULT_TASK)
    ep = Episode(task)
    try:
        assert ep.cell_margin() == 0.0  # docked by the map: no prior to widen by
        clear = ep.checker().clearance(ep.q_hold)
        ep.belief.base_cov = np.diag(np.square([0.002, 0.002, 0.001]))
        pose = (*task.scene.robot.base_xy, task.scene.robot.base_yaw)
        ep.belief.drove(pose, travel=0.5, drift=0.012)  # a short drive: 6 mm 1 σ, well inside the clearance
        want = E.SPREAD_SIGMAS * ep.belief.unseen_spread(E.REACH)
        assert ep.cell_margin() == pytest.approx(want, abs=1e-3)
        assert ep.checker().cell_margin == ep.cell_margin()
        ep.belief.drove(pose, travel=50.0, drift=0.012)  # 0.6 m 1 σ: capped where the arm stands
        assert ep.cell_margin() == pytest.approx(clear - E.MARGIN_KEPT, abs=1e-3)
        assert ep.checker().is_valid(ep.q_hold)
    finally:
        ep.close()


def test_a_widened_cell_that_leaves_no_look_pose_is_narrowed_until_one_is_reached(monkeypatch):
    """ECMS episode 12: the widened cell left the station's look no pose the arm could plan to (not_localised);
    the same look in the plain cell had succeeded. The margin is halved, then dropped, and the look tried again."""
    from executive.execution import episode as E
    from executive.execution import localise as L

    task = load_task(DEFAULT_TASK)
    ep = Episode(task)
    tried = []

    def look(e, fixture):
        if fixture == "station":
            tried.append(e.cell_margin())
        if e.cell_margin() > 0.0:
            return Outcome.fail(Reason.NOT_LOCALISED, "no look pose the arm reaches", unreached=6)
        return Outcome.ok("seen")

    monkeypatch.setattr(L, "_localise_fixture", look)
    try:
        ep.belief.base_cov = np.diag(np.square([0.002, 0.002, 0.001]))
        ep.belief.drove((*task.scene.robot.base_xy, task.scene.robot.base_yaw), travel=3.5, drift=0.012)
        ep.step_name = task.labels[0]
        out = L.localise(ep)
    finally:
        ep.close()
    assert out.success, out.detail
    assert tried[0] > 2 * E.MARGIN_FLOOR and tried[-1] == 0.0
    assert all(b <= a / 2 + 1e-9 for a, b in zip(tried, tried[1:]))  # each try in a cell at most half as wide
    assert all(m >= E.MARGIN_FLOOR for m in tried[:-1])
    assert out.metrics["station.cell_margin_mm"] == 0.0
