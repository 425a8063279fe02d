"""The coal collision model agrees with the scene's geometry."""

import numpy as np
import pinocchio as pin
import pytest

from executive.sim.model import ArmModel
from executive.motion import CollisionChecker, cartesian_path, pose
from executive.sim.scene import build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec


@pytest.fixture(scope="module")
def lab():
    doc, _ = load_yaml("tasks/electrolyte_transfer.yaml")
    spec = validate(SceneSpec, doc["scene"], "electrolyte_transfer.yaml")
    return spec, build_scene(spec)


def test_home_configuration_is_collision_free(lab):
    # the task starts at home: a checker that rejected it would make every plan invalid_start
    spec, layout = lab
    assert CollisionChecker(layout).first_collision(np.array(spec.robot.home)) is None


def test_checker_uses_the_same_kinematics_as_the_arm_model(lab):
    # planner and controller must agree on where the TCP is, or a valid plan hits the glass
    spec, layout = lab
    q = np.array(spec.robot.home)
    assert np.allclose(CollisionChecker(layout).tcp(q).translation, ArmModel().fk(q)[0], atol=1e-9)


def test_broad_phase_agrees_with_the_exhaustive_pair_loop(lab):
    # the broad phase only prunes: on random configurations it must decide exactly as every pair does
    _, layout = lab
    c = CollisionChecker(layout)
    rng = np.random.default_rng(0)
    for q in rng.uniform(-np.pi, np.pi, (300, 6)):
        assert c.is_valid(q) == (not pin.computeCollisions(c.model, c.data, c.geom, c.gdata, q, True))


def test_first_collision_names_a_pair_that_collides_exactly_where_every_pair_is_checked(lab):
    # it asks the broad phase first: the name must still come wherever the exhaustive loop finds a contact, and be
    # a pair that does touch
    _, layout = lab
    c = CollisionChecker(layout)
    names = {f"{c.geom.geometryObjects[p.first].name} – {c.geom.geometryObjects[p.second].name}": k
             for k, p in enumerate(c.geom.collisionPairs)}
    hits = 0
    for q in np.random.default_rng(1).uniform(-np.pi, np.pi, (200, 6)):
        hit = c.first_collision(q)
        exhaustive = pin.computeCollisions(c.model, c.data, c.geom, c.gdata, q, False)
        assert (hit is not None) == exhaustive
        if hit is not None:
            hits += 1
            assert c.gdata.collisionResults[names[hit]].isCollision(), hit
    assert 20 < hits < 200  # both kinds of configuration were asked about


def test_folding_the_elbow_shut_is_a_self_collision(lab):
    # elbow at 3.1 rad lays the forearm back on the upper arm: the wrist lands on the upper arm
    _, layout = lab
    hit = CollisionChecker(layout).first_collision(np.array([0.0, -1.57, 3.1, 0.0, 0.0, 0.0]))
    assert hit is not None and "." not in hit  # both names are robot links, no scene body


def test_straight_approach_through_the_closed_sash_hits_the_glass_and_open_sash_lets_it_through(lab):
    # from 12 cm in front of the station's centre, 20 cm straight in: the closed sash's glass is in the way
    from executive.motion import solve_ik
    spec, layout = lab
    arm = ArmModel()
    R = np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]]).astype(float)
    p = layout.X_WS[:3, 3] + np.array([-0.12, 0.0, 0.15])
    _, q0 = solve_ik(arm, pose(p, R), np.array(spec.robot.home), checker=CollisionChecker(layout))
    goal = pose(p + layout.approach_W * 0.20, R)
    closed, _ = cartesian_path(arm, q0, goal, checker=CollisionChecker(layout, sash_opening=0.0))
    assert closed.reason == "in_collision" and "station.sash" in closed.detail
    opened, path = cartesian_path(arm, q0, goal, checker=CollisionChecker(layout, sash_opening=0.25))
    assert opened.success, opened.detail
    assert np.linalg.norm(arm.fk(path[-1])[0] - goal[:3, 3]) < 1e-4


def test_a_held_vessel_is_allowed_to_touch_the_fingers_but_not_the_bench(lab):
    from executive.motion import Attached
    spec, layout = lab
    c = CollisionChecker(layout, attached=Attached.vessel_in_grasp(0.035, 0.095, 0.055), finger_opening=0.02)
    q = np.array(spec.robot.home)
    assert c.first_collision(q) is None  # fingers squeeze the glass by design
    assert any("held" in n for n in c._names)
    assert ("hande_body", "held") not in c.allowed  # the 70 mm fingers keep the palm off the glass


def test_a_vessel_in_grasp_stands_upright_with_its_bottom_below_the_pads(lab):
    # R_vessel puts the TCP's y axis along world +z: the cylinder's axis must be TCP +y, bottom 55 mm down
    from executive.motion import Attached
    a = Attached.vessel_in_grasp(0.035, 0.095, 0.055)
    assert np.allclose(a.X_TB[:3, 2], [0, 1, 0]) and np.allclose(a.X_TB[:3, 3], [0, -0.055, 0])
    top = a.X_TB[:3, :3] @ [0, 0, 0.095] + a.X_TB[:3, 3]
    assert np.isclose(top[1], 0.040)  # the rim 40 mm above the pads


def test_penetration_is_how_far_a_configuration_went_into_the_padded_model(lab):
    # straight at the closed sash: 4 mm past the first contact, the fingers are 4 mm into the padded glass (the
    # executed-clearance check reports this depth as the shortfall of a plan's padding)
    from executive.motion import solve_ik
    spec, layout = lab
    arm, checker = ArmModel(), CollisionChecker(layout, sash_opening=0.0)
    R = np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]]).astype(float)
    p0 = layout.X_WS[:3, 3] + np.array([-0.12, 0.0, 0.15])
    _, q = solve_ik(arm, pose(p0, R), np.array(spec.robot.home), checker=checker)
    assert checker.penetration(q) == (0.0, "")
    first = None
    for k in range(400):  # 0.5 mm steps along the approach
        _, q = solve_ik(arm, pose(p0 + layout.approach_W * (k * 5e-4), R), q)
        if checker.penetration(q)[0] > 0.0:
            first = k * 5e-4
            break
    assert first is not None
    _, q = solve_ik(arm, pose(p0 + layout.approach_W * (first + 0.004), R), q)
    depth, pair = checker.penetration(q)
    assert depth == pytest.approx(0.004, abs=6e-4) and "station.sash" in pair


def test_a_cell_margin_widens_the_scene_on_the_floor_not_in_height(lab):
    # the odometry's error moves the cell in the plane; the floor is level, so the bench top stays where it is
    _, layout = lab
    plain, wide = CollisionChecker(layout), CollisionChecker(layout, cell_margin=0.05)
    grown = 0
    for a, b in zip(plain.geom.geometryObjects, wide.geom.geometryObjects):
        if a.name.startswith("bench.") and hasattr(a.geometry, "halfSide"):
            assert np.allclose(b.geometry.halfSide - a.geometry.halfSide, [0.05, 0.05, 0.0])
            grown += 1
    assert grown >= 1


def test_clearance_is_positive_exactly_where_the_arm_is_clear_of_the_scene(lab):
    # the cell margin is capped by the start's clearance: its sign must agree with the scene pairs' verdict
    spec, layout = lab
    c = CollisionChecker(layout)
    home = np.array(spec.robot.home)
    assert c.clearance(home) > 0.0
    assert CollisionChecker(layout, cell_margin=0.9 * c.clearance(home)).is_valid(home)
    touching = 0
    for q in np.random.default_rng(2).uniform(-np.pi, np.pi, (150, 6)):
        scene_hit = any("." in b for _, b in c.colliding_pairs(q))  # scene links are named body.link
        d = c.clearance(q)
        assert (d <= 0.0) == scene_hit, (d, c.colliding_pairs(q))
        touching += scene_hit
    assert 10 < touching < 150
