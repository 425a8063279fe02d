"""RRT* solves every joint-space transit the electrolyte task poses, reproducibly per seed."""

import numpy as np
import pytest

from executive.sim.model import ArmModel
from executive.motion import Attached, CollisionChecker, Planner, solve_ik
from executive.motion.poses import GraspGeometry
from executive.sim.scene import build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec

HELD_FINGER_OPENING = 0.020  # m per finger: pad faces (15 mm + q) on the 35 mm radius


@pytest.fixture(scope="module")
def task():
    doc, _ = load_yaml("tasks/electrolyte_transfer.yaml")
    spec = validate(SceneSpec, doc["scene"], "electrolyte_transfer.yaml")
    lay = build_scene(spec)
    arm, G, v = ArmModel(), GraspGeometry(lay), spec.vessel
    closed, open_ = CollisionChecker(lay, sash_opening=0.0), CollisionChecker(lay, sash_opening=0.25)
    held = CollisionChecker(lay, sash_opening=0.25, vessel_W=None, finger_opening=HELD_FINGER_OPENING,
                            attached=Attached.vessel_in_grasp(v.radius, v.height, v.grasp_height))

    def ik(X, q_seed, c):
        out, q = solve_ik(arm, X, q_seed, checker=c)
        assert out.success, out.detail
        return q

    home = np.array(spec.robot.home)
    q1 = ik(G.pre_handle(0.0), home, closed)
    q2a = ik(G.pre_handle(0.25), q1, open_)
    q2b = ik(G.pre_vessel(), q2a, open_)
    q3a = ik(G.pre_vessel(lifted=True), q2b, held)
    q3b = ik(G.above_holder(), q3a, held)
    q5a = ik(G.pre_vessel(), q3b, open_)
    q5b = ik(G.pre_handle(0.25), q5a, open_)
    q6a = ik(G.pre_handle(0.0), q5b, closed)
    return {"home→pre_handle": (closed, home, q1), "pre_handle→pre_vessel": (open_, q2a, q2b),
            "pre_vessel_lifted→above_holder": (held, q3a, q3b), "above_holder→pre_vessel_lifted": (held, q3b, q3a),
            "pre_vessel→pre_handle": (open_, q5a, q5b), "pre_handle→home": (closed, q6a, home)}


def _dense_valid(checker, path, step=0.002):
    for a, b in zip(path[:-1], path[1:]):
        n = max(2, int(np.ceil(np.max(np.abs(b - a)) / step)))
        if not all(checker.is_valid(a + s * (b - a)) for s in np.linspace(0, 1, n)):
            return False
    return True


@pytest.mark.parametrize("name", ["home→pre_handle", "pre_handle→pre_vessel", "pre_vessel_lifted→above_holder",
                                  "above_holder→pre_vessel_lifted", "pre_vessel→pre_handle", "pre_handle→home"])
def test_every_task_transit_is_solved_exactly_and_collision_free(task, name):
    # the carried vessel must go round the station's side wall 4 cm above the bench: RRT* must find it
    checker, a, b = task[name]
    out, path = Planner(checker, seed=0).plan(a, b)
    assert out.success, out.detail
    assert np.array_equal(path[0], a) and np.array_equal(path[-1], b)
    assert _dense_valid(checker, path)


def test_the_held_vessel_transit_needs_a_detour_round_the_station_corner(task):
    # the straight joint edge swings the hand and the glass through the station's −y post and side wall
    checker, a, b = task["pre_vessel_lifted→above_holder"]
    hits = {h.split("#")[0] for s in np.linspace(0, 1, 200) for h in checker.collisions(a + s * (b - a))}
    assert "held – station.station_frame" in hits


def test_the_same_seed_gives_the_same_path_whatever_ran_before(task):
    # OMPL's seed generator is re-seeded per plan: an unrelated plan in between changes nothing
    checker, a, b = task["above_holder→pre_vessel_lifted"]
    _, p1 = Planner(checker, seed=5).plan(a, b)
    Planner(checker, seed=11).plan(b, a)
    _, p2 = Planner(checker, seed=5).plan(a, b)
    assert p1 is not None and np.array_equal(p1, p2)
