"""The wrist camera's images and what perception makes of them: tags, poses, the vessel.

Rendered by the simulator from camera poses set directly (no arm motion), so each test is one
or a few images; the truth is the scene's own geometry.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from executive.perception.fiducials import View, detect, fit_planar, planar, planar_delta, view_pose
from executive.perception.vessel import find_vessel
from executive.sim.camera import D405, CameraNoise
from executive.sim.scene import build_scene
from executive.sim.tags import holder_tags, marker_image, station_tags
from executive.sim.world import World
from executive.task.spec import load_task

from conftest import DEFAULT_TASK, look_at

CAM = D405


def _cell(opening: float):
    task = load_task(DEFAULT_TASK).updated({"scene.station.sash.initial_opening": opening})
    layout = build_scene(task.scene)
    return task, layout, World(layout, task.sim)


@pytest.fixture(scope="module")
def cell():
    """The cell with its sash closed: the header's tags in view."""
    task, layout, world = _cell(0.0)
    with world:
        yield task, layout, world


@pytest.fixture(scope="module")
def open_cell():
    """The cell with its sash raised: the vessel in view through the opening."""
    task, layout, world = _cell(0.3)
    with world:
        yield task, layout, world


def _render(world: World, X_WC: np.ndarray, rng: np.random.Generator | None = None):
    rgb, z = world.render_camera(X_WC, CAM.K, (CAM.width, CAM.height), near=0.01, far=1.5)
    if rng is not None:
        rgb = np.clip(rgb + rng.normal(0.0, 2.0, rgb.shape), 0, 255).astype(np.uint8)
    return rgb, z


def _project(X_WC: np.ndarray, P_W: np.ndarray) -> np.ndarray:
    X_CW = np.linalg.inv(X_WC)
    P = P_W @ X_CW[:3, :3].T + X_CW[:3, 3]
    return P[:, :2] / P[:, 2:3] * (CAM.fx, CAM.fy) + (CAM.cx, CAM.cy)


def _front(layout, task):
    tags = {t.id: t for t in station_tags(task.scene) if t.group == "front"}
    centre = np.mean([(layout.X_WS @ t.X_OT)[:3, 3] for t in tags.values()], axis=0)
    return tags, centre


def test_the_render_puts_a_point_where_the_pinhole_model_says_to_a_tenth_of_a_pixel(cell):
    """TinyRenderer samples pixels at integer window coordinates; the projection built from K corrects for it, so a
    tag's outer corners, refined by the AprilTag method and shifted its half pixel, match the projected truth."""
    task, layout, world = cell
    tags, centre = _front(layout, task)
    errors = []
    for dx in (-0.02, 0.0, 0.03):
        X = look_at(centre, centre + np.array([-0.32 + dx, 0.01, -0.10]))
        rgb, _ = _render(world, X)
        for d in detect(rgb, list(tags)):
            errors.append(d.corners - _project(X, (layout.X_WS @ np.c_[tags[d.id].corners(), np.ones(4)].T).T[:, :3]))
    e = np.concatenate(errors)
    assert len(e) >= 24
    assert np.all(np.abs(e.mean(axis=0)) < 0.1), e.mean(axis=0)  # no half-pixel bias left
    assert np.sqrt(np.mean(e ** 2)) < 0.5  # the refinement's own scatter on a renderer without anti-aliasing


def test_the_marker_texture_is_the_tag_inside_a_white_quiet_zone():
    """OpenCV draws the 8-cell tag (black border included) filling its image: one white cell is added all round."""
    img = marker_image(3, px_per_cell=4)
    assert img.shape == (40, 40)
    assert img[:4].min() == 255 and img[:, :4].min() == 255  # the quiet zone
    assert img[4:8, 4:36].max() == 0  # the black border's top row


def test_the_station_is_localised_from_its_tags_to_a_millimetre_and_a_fifth_of_a_degree(cell):
    """Two noisy views of the header's three tags, fitted in the plane (x, y, turn) from a prior 12 mm and 1.2° off."""
    task, layout, world = cell
    tags, centre = _front(layout, task)
    rng = np.random.default_rng(3)
    views = []
    for shift in (-0.04, 0.04):
        X = look_at(centre + np.array([0.0, shift, 0.0]), centre + np.array([-0.30, shift, -0.12]))
        views.append(View(detect(_render(world, X, rng)[0], list(tags)), X, CAM.K))
    prior = planar(0.008, -0.009, math.radians(1.2)) @ layout.X_WS
    fit = fit_planar(views, tags, prior, max_reprojection_px=1.5)
    assert fit is not None and fit.tags == 3 and fit.views == 2
    dx, dy, dyaw = planar_delta(layout.X_WS, fit.X_WO)
    assert math.hypot(dx, dy) < 1e-3 and abs(math.degrees(dyaw)) < 0.2, (dx, dy, math.degrees(dyaw))
    assert fit.rms_px < 1.0


def test_one_tag_gives_a_six_dof_pose_by_ippe_within_a_few_millimetres(cell):
    """A single square's pose (OpenCV's IPPE for squares): its range is the weak direction, a few millimetres."""
    task, layout, world = cell
    tags, centre = _front(layout, task)
    one = {1: tags[1]}
    c = (layout.X_WS @ tags[1].X_OT)[:3, 3]
    X = look_at(c, c + np.array([-0.25, 0.0, -0.06]))
    X_WO, rms, n = view_pose(View(detect(_render(world, X)[0], [1]), X, CAM.K), one)
    assert n == 1 and rms < 1.0
    assert np.linalg.norm(X_WO[:3, 3] - layout.X_WS[:3, 3]) < 0.006


def test_the_holder_is_found_from_its_tags_to_a_millimetre_and_a_fifth_of_a_degree(cell):
    """The plate's three tags, seen steeply from above (the look's 45°) from a prior 7 mm and 0.5° off."""
    task, layout, world = cell
    tags = {t.id: t for t in holder_tags(task.scene)}
    centre = np.mean([(layout.X_WH @ t.X_OT)[:3, 3] for t in tags.values()], axis=0)
    rng = np.random.default_rng(5)
    views = [View(detect(_render(world, X, rng)[0], list(tags)), X, CAM.K)
             for X in (look_at(centre, centre + np.array([-0.20, s, 0.20])) for s in (-0.04, 0.04))]
    prior = planar(-0.004, 0.006, math.radians(0.5)) @ layout.X_WH
    fit = fit_planar(views, tags, prior, max_reprojection_px=1.5)
    assert fit is not None and fit.tags == 3
    dx, dy, dyaw = planar_delta(layout.X_WH, fit.X_WO)
    assert math.hypot(dx, dy) < 1e-3 and abs(math.degrees(dyaw)) < 0.2, (dx, dy, math.degrees(dyaw))


def test_a_view_without_the_tags_gives_no_estimate(cell):
    """Looking away from every tag: nothing to fit, and the fit says so instead of returning the prior."""
    task, layout, world = cell
    tags, centre = _front(layout, task)
    X = look_at(centre + np.array([0.0, 0.0, 1.0]), centre + np.array([-0.3, 0.0, 0.6]))  # at the ceiling
    assert fit_planar([View(detect(_render(world, X)[0], list(tags)), X, CAM.K)], tags, layout.X_WS,
                      max_reprojection_px=1.5) is None


def test_the_vessel_is_found_in_a_noisy_depth_image_to_half_a_millimetre(open_cell):
    """Depth points on the beaker's side (rendered as a 96-facet surface), noise of a D405 at 0.25 m: the circle of
    known radius fitted by RANSAC lands on the vessel's axis."""
    task, layout, world = open_cell
    v = layout.vessel_home_W
    target = v + np.array([0.0, 0.0, 0.05])
    X = look_at(target, target + np.array([-0.22, 0.02, 0.13]))
    _, z = _render(world, X)
    noise = CameraNoise()
    rng = np.random.default_rng(11)
    depth = (z + rng.standard_normal(z.shape) * noise.depth_sigma(z, CAM.fy)).astype(np.float32)
    depth[(z < CAM.min_depth) | (z > CAM.max_depth)] = 0.0
    spec = task.scene.vessel
    fit = find_vessel(depth, CAM.K, X, prior_xy=v[:2] + (0.006, -0.004), floor_z=v[2], radius=spec.radius,
                      height=spec.height, search_radius=0.03, rng=rng)
    assert fit is not None and fit.inliers > 1000
    assert np.linalg.norm(fit.xy - v[:2]) < 5e-4
    assert abs(fit.radius_free - spec.radius) < 1e-3


def test_an_empty_floor_is_no_vessel(open_cell):
    """Where the map says a vessel stands but none does: too few side points, vessel_not_found's case."""
    task, layout, world = open_cell
    v = layout.vessel_home_W + np.array([0.0, 0.12, 0.0])  # 12 cm aside: only the floor and the wall
    target = v + np.array([0.0, 0.0, 0.05])
    X = look_at(target, target + np.array([-0.22, 0.0, 0.13]))
    _, z = _render(world, X)
    spec = task.scene.vessel
    assert find_vessel(z.astype(np.float32), CAM.K, X, prior_xy=v[:2], floor_z=v[2], radius=spec.radius,
                       height=spec.height, search_radius=0.02, rng=np.random.default_rng(0)) is None


def test_the_depth_noise_grows_with_the_square_of_the_range():
    """A stereo camera's RMS error is z²·σ_d/(f·b): the D405 (b = 18 mm, σ_d = 0.08 px) has 1 mm at 0.3 m."""
    n = CameraNoise()
    assert n.depth_sigma(0.3, CAM.fy) == pytest.approx(0.3**2 * 0.08 / (CAM.fy * 0.018))
    assert 0.8e-3 < n.depth_sigma(0.3, CAM.fy) < 1.2e-3
    assert n.depth_sigma(0.6, CAM.fy) == pytest.approx(4 * n.depth_sigma(0.3, CAM.fy))


def test_the_d405_intrinsics_give_its_datasheet_field_of_view():
    """58° vertical and square pixels on 848 × 480: 88.8° horizontally, the datasheet's 87° ± 3°."""
    assert math.degrees(2 * math.atan(CAM.height / 2 / CAM.fy)) == pytest.approx(58.0, abs=1e-9)
    assert 84.0 <= math.degrees(2 * math.atan(CAM.width / 2 / CAM.fx)) <= 90.0
    assert (CAM.cx, CAM.cy) == ((CAM.width - 1) / 2, (CAM.height - 1) / 2)
