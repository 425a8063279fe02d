"""How well a look knows what it fitted, and how the belief weighs a look against the odometry.

A planar fit's covariance (its Jacobian scaled by its residual) must predict the scatter of its
estimates over noisy corners; a holder's tags, a few centimetres apart, must fix its turn several
times worse than the station's header; and after a drive the first fixture seen corrects the base
by the weighted mean of the fit and of what the odometry kept, which is what keeps a holder's
poorly fixed turn from putting the base 60 mm off at the next dock.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from executive.execution.belief import MAP_SIGMA, Belief
from executive.perception.fiducials import (CORNER_SIGMA, Detection, PlanarFit, View, apply_about, fit_planar,
                                            planar_delta, project)
from executive.sim.camera import D405
from executive.sim.scene import build_scene
from executive.sim.tags import holder_tags, station_tags
from executive.task.spec import load_task

from conftest import DEFAULT_TASK, look_at

CAM = D405


def _views(tags, X_WO, cameras, sigma_px, rng):
    """Synthetic detections: each tag's corners projected from its true pose, with Gaussian noise (px)."""
    out = []
    for X_WC in cameras:
        X_CW = np.linalg.inv(X_WC)
        dets = []
        for t in tags.values():
            P = t.corners() @ X_WO[:3, :3].T + X_WO[:3, 3]
            dets.append(Detection(t.id, project(CAM.K, X_CW, P) + rng.normal(0.0, sigma_px, (4, 2))))
        out.append(View(tuple(dets), X_WC, CAM.K))
    return out


@pytest.fixture(scope="module")
def layout():
    task = load_task(DEFAULT_TASK)
    return task, build_scene(task.scene)


def _setups(task, layout):
    front = {t.id: t for t in station_tags(task.scene) if t.group == "front"}
    holder = {t.id: t for t in holder_tags(task.scene)}
    c_s = np.mean([(layout.X_WS @ t.X_OT)[:3, 3] for t in front.values()], axis=0)
    c_h = np.mean([(layout.X_WH @ t.X_OT)[:3, 3] for t in holder.values()], axis=0)
    station = (front, layout.X_WS, [look_at(c_s + [0, s, 0], c_s + [-0.30, s, -0.12]) for s in (-0.04, 0.04)])
    held = (holder, layout.X_WH, [look_at(c_h + [0, s, 0], c_h + [-0.30, s, 0.09]) for s in (-0.04, 0.04)])
    return station, held


def test_a_fits_covariance_predicts_the_scatter_of_its_estimates(layout):
    """Over 150 draws of 0.5 px corner noise, each parameter's spread is within 30 % of the predicted σ: the
    covariance is what the belief weighs a look by, so it must be the look's real uncertainty."""
    task, L = layout
    for tags, X_WO, cameras in _setups(task, L):
        rng = np.random.default_rng(11)
        prior = apply_about(X_WO, (0.004, -0.003, math.radians(0.4)))
        fits = [fit_planar(_views(tags, X_WO, cameras, 0.5, rng), tags, prior, max_reprojection_px=3.0)
                for _ in range(150)]
        offsets = np.array([f.offset for f in fits])
        predicted = np.sqrt(np.mean([np.diag(f.covariance) for f in fits], axis=0))
        assert np.allclose(np.std(offsets, axis=0), predicted, rtol=0.3), (np.std(offsets, axis=0), predicted)


def test_the_holders_close_tags_fix_its_turn_several_times_worse_than_the_header(layout):
    """The turn is measured by the tags' spread: the header's tags span 0.4 m, the holder's a few centimetres."""
    task, L = layout
    rng = np.random.default_rng(5)
    sd = []
    for tags, X_WO, cameras in _setups(task, L):
        fit = fit_planar(_views(tags, X_WO, cameras, 0.3, rng), tags, X_WO, max_reprojection_px=3.0)
        sd.append(math.sqrt(fit.covariance[2, 2]))
    assert sd[1] > 4 * sd[0], [math.degrees(s) for s in sd]


def test_a_fit_is_never_trusted_beyond_whole_pixel_corners(layout):
    """Noise-free corners leave no residual; the covariance still counts each corner as CORNER_SIGMA px."""
    task, L = layout
    (tags, X_WO, cameras), _ = _setups(task, L)
    fit = fit_planar(_views(tags, X_WO, cameras, 0.0, np.random.default_rng(0)), tags, X_WO, max_reprojection_px=3.0)
    noisy = fit_planar(_views(tags, X_WO, cameras, CORNER_SIGMA, np.random.default_rng(1)), tags, X_WO,
                       max_reprojection_px=3.0)
    assert fit.rms_px < 1e-6
    assert np.diag(fit.covariance) == pytest.approx(np.diag(noisy.covariance), rel=0.5)


def _fit(X_WO, offset, sd):
    """A fit that saw the fixture ``offset`` (about its own origin) with these σ (m, m, rad)."""
    X = apply_about(X_WO, offset)
    return PlanarFit(X, planar_delta(X_WO, X), 0.5, 3, 2, 0, (0.5, 0.5), tuple(offset), np.diag(np.square(sd)))


def test_the_first_look_at_the_first_dock_is_the_fit_alone(layout):
    """Docked by its LiDAR map alone, the robot has no prior: the base takes the fit's correction exactly."""
    task, L = layout
    a, b = Belief(task.scene), Belief(task.scene)
    fit = _fit(L.X_WS, (0.004, -0.006, math.radians(0.8)), (1e-4, 1e-4, 1e-3))
    applied = a.locate_base(fit, L.X_WS, 1.0, seen="station")
    b.correct_base(fit.correction, 1.0)
    assert applied == fit.correction and a.scene == b.scene
    assert a.base_cov is not None and math.sqrt(a.base_cov[2, 2]) == pytest.approx(math.hypot(1e-3, MAP_SIGMA[2]))


def test_after_a_drive_a_poorly_fixed_turn_is_weighed_against_the_odometrys_heading(layout):
    """The odometry kept the heading to 0.3°; a holder's fit says 2.2° ± 0.9°: the base turns by about a tenth of
    that, while the fit's well-measured shift is taken almost whole."""
    task, L = layout
    b = Belief(task.scene)
    b.base_cov = np.diag(np.square([0.01, 0.01, math.radians(0.05)]))
    b.drove((0.0, -3.5, 0.0), travel=3.5, turn=0.0, drift=0.012)
    sd_yaw = math.sqrt(b.base_cov[2, 2])
    assert sd_yaw == pytest.approx(math.radians(0.05))
    # the heading's error swings the end of the drive sideways: 3.5 m × σ_yaw across the way it drove
    assert b.base_cov[0, 0] == pytest.approx(0.01 ** 2 + (3.5 * sd_yaw) ** 2 + (0.012 * 3.5) ** 2)
    X_WO = L.X_WH.copy()
    X_WO[:2, 3] += (0.0, -3.5)
    fit = _fit(X_WO, (-0.027, -0.051, math.radians(-2.19)), (0.0007, 0.0009, math.radians(0.88)))
    applied = b.locate_base(fit, X_WO, 60.0, seen="holder")
    fused_turn = math.degrees(applied[2])
    prior_sd = math.hypot(math.radians(0.05), MAP_SIGMA[2])
    weight = prior_sd ** 2 / (prior_sd ** 2 + math.radians(0.88) ** 2)
    assert fused_turn == pytest.approx(-2.19 * weight, abs=0.1), fused_turn
    r = b.scene.robot
    T = np.eye(4)
    T[:2, :2] = ((math.cos(r.base_yaw), -math.sin(r.base_yaw)), (math.sin(r.base_yaw), math.cos(r.base_yaw)))
    T[:2, 3] = r.base_xy
    T_old = np.eye(4)
    T_old[:2, 3] = (0.0, -3.5)
    seen = (np.linalg.inv(T_old) @ fit.X_WO)[:2, 3]  # where the fit put the holder, relative to the robot
    believed = (np.linalg.inv(T) @ X_WO)[:2, 3]  # … and where the belief now has it
    assert np.hypot(*(believed - seen)) < 0.002, believed - seen
    # relative to the holder the heading is now known better than before; relative to the rest of the map, the
    # holder's own place on it (MAP_SIGMA) adds to that
    assert math.sqrt(b.base_cov[2, 2]) < math.hypot(prior_sd, MAP_SIGMA[2])


def test_the_cells_spread_counts_only_after_a_drive_until_a_fixture_is_seen(layout):
    """Docked by its LiDAR map the map is the only prior (no spread to widen the cell by); after a drive the
    odometry's error is the spread, its worst direction plus the heading's swing at the reach; a look ends it."""
    task, L = layout
    b = Belief(task.scene)
    assert b.unseen_spread(1.0) == 0.0
    fit = _fit(L.X_WS, (0.002, 0.001, 0.0), (1e-4, 1e-4, 1e-3))
    b.locate_base(fit, L.X_WS, 1.0, seen="station")
    assert b.unseen_spread(1.0) == 0.0  # seen here: the arm works relative to the station
    b.drove((0.0, -3.5, 0.0), travel=3.5, turn=0.5, drift=0.012)
    C = b.base_cov
    expected = math.sqrt(np.linalg.eigvalsh(C[:2, :2])[-1]) + 1.0 * math.sqrt(C[2, 2])
    assert b.unseen_spread(1.0) == pytest.approx(expected)
    assert b.unseen_spread(1.0) > 0.012 * 3.5  # at least the travel's own share
    b.locate_base(fit, L.X_WS, 2.0, seen="station")
    assert b.unseen_spread(1.0) == 0.0
