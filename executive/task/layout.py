"""Static layout rules: the cell's geometry and the steps' order, checked before the clock starts.

Pure geometry on the spec (no simulator): every object as a footprint in the world's x–y
plane (a convex polygon; the vessel's disc as an inscribed 16-gon) with a height interval,
as :mod:`executive.sim.scene` builds it. A rule is broken only when it surely is: overlaps
must exceed :data:`TOLERANCE`, shapes are never grown, and the reach bound is the arm's
largest possible one (:mod:`executive.task.arm`). Each broken rule raises
:class:`~executive.task.types.Invalid` with the key path of the first object and a message
naming both.

Scene rules (:func:`check_scene`, run by ``SceneSpec``'s validator, paths below ``scene``):

* supports: the vessel stands inside the station clear of its walls, on the bench; the
  holder's whole plate (socket + 10 mm margin) lies on its bench (``holder.bench``, one of
  ``benches``, or the station's);
* no overlaps among the holder, the station (enclosure, the sash and handle in front of it,
  up to the raised sash's top), the vessel, each obstacle and the Ridgeback (its box, 3-D);
  obstacles may overlap one another (a shelf made of several boxes);
* the holder's socket rim stays below the finger pads at the grasp height;
* the vessel's and the holder's grasp points lie within the arm's reach (TCP included) from
  where the robot starts or from one of its docks; each dock's Ridgeback box, and each further
  bench, overlaps nothing (the holder stands on its own bench);
* no obstacle touches the robot at its home configuration (URDF collision shapes).

Task rules (:func:`check_task`, run by ``TaskSpec``'s validator, paths from the task root):

* the vessel is placed only once grasped, returned only once placed; ``open_window`` and
  ``close_window`` need empty fingers (not between ``grasp_vessel`` and ``place_in_holder``);
* ``grasp_vessel`` and ``return_vessel`` need the sash open far enough for the lifted vessel
  (its height, or the gripper's top, + the 30 mm lift) — by an earlier ``open_window`` (to
  ``cartesian.window_opening``) not closed again since, or by ``initial_opening``; the station's
  ``opening_height`` must let it through too;
* ``close_window`` needs a sash that is open: an earlier ``open_window`` or ``initial_opening`` > 0;
* ``cartesian.window_opening`` ≤ the sash travel, and the handle within reach when a step moves it;
* in a scene with docks, every step reaches what it works at from the dock it runs at (the last
  drive's, or where the robot starts).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from executive.task.arm import REACH, robot_geometry, rotz
from executive.task.types import Invalid

# The specs import this module (their validators call it), so it names their types without
# importing them: a SceneSpec and a TaskSpec, read by attribute.
SceneSpec = TaskSpec = Any

__all__ = ["check", "check_scene", "check_task", "TOLERANCE", "STATION_FLOOR", "SASH_GAP", "SASH_RAIL",
           "PLATE_MARGIN", "VESSEL_LIFT", "PAD_HALF_HEIGHT", "HANDE_RADIUS", "TAG_PLATE_RISE", "TAG_PLATE_WIDTH", "TAG_PLATE_BACK"]

TOLERANCE = 1e-4  #: m; overlaps and overhangs up to 0.1 mm are rounding, not layout errors
# The geometry executive.sim.scene and executive.motion.poses build (the task layer may not import
# them; tests/test_layout.py checks each value against its source):
STATION_FLOOR = 0.010  #: station floor plate (m): the vessel stands this far above the bench
SASH_GAP = 0.003  #: sash glass to the front frame (m)
SASH_RAIL = 0.012  #: the sash's bottom rail depth (m): the glass's front face is at least this far out
PLATE_MARGIN = 0.010  #: the holder's base plate reaches this far beyond the socket's outer wall (m)
VESSEL_LIFT = 0.030  #: the vessel is lifted this far off its support before it moves sideways (m)
PAD_HALF_HEIGHT = 0.0105  #: half the 21 mm finger pad (m)
HANDE_RADIUS = 0.0375  #: the Hand-E body's radius about the approach axis (m)
#: How far the holder's tag plate rises above its socket's rim (m): two tag margins and a 44 mm tag, and how
#: wide it is (executive.sim.tags builds it; tests/test_layout.py checks the two agree).
TAG_PLATE_RISE = 0.068
TAG_PLATE_WIDTH = 0.180
TAG_PLATE_BACK = 0.015  #: m; … and how far its back stands beyond a zero-clearance socket's outer wall

_SASH_STEPS = ("open_window", "close_window")


# ----------------------------------------------------------------------------- shapes
class _Solid:
    """A vertical prism: convex footprint (k, 2) in the world x–y plane and a z interval (m)."""

    def __init__(self, polygon: np.ndarray, z0: float, z1: float) -> None:
        self.poly, self.z0, self.z1 = polygon, z0, z1


def _rect(cx: float, cy: float, yaw: float, x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    """A rectangle [x0, x1] × [y0, y1] in a frame at (cx, cy) turned by ``yaw``, as world corners (4, 2)."""
    local = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return local @ rotz(yaw)[:2, :2].T + (cx, cy)


def _disc(cx: float, cy: float, r: float, n: int = 16) -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def _depth(a: _Solid, b: _Solid) -> float:
    """How far two prisms interpenetrate (m): the least overlap over every separating axis; ≤ 0 if apart."""
    z = min(a.z1, b.z1) - max(a.z0, b.z0)
    best = z
    for poly in (a.poly, b.poly):
        edges = np.roll(poly, -1, axis=0) - poly
        for n in np.column_stack([-edges[:, 1], edges[:, 0]]):
            n = n / np.linalg.norm(n)
            pa, pb = a.poly @ n, b.poly @ n
            best = min(best, min(pa.max(), pb.max()) - max(pa.min(), pb.min()))
    return float(best)


def _overhang(inner: np.ndarray, cx: float, cy: float, sx: float, sy: float) -> float:
    """How far the polygon ``inner`` reaches beyond an axis-aligned rectangle (m); ≤ 0 inside."""
    return float(max(np.max(np.abs(inner[:, 0] - cx) - sx / 2), np.max(np.abs(inner[:, 1] - cy) - sy / 2)))


def _fmt_xy(xy: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{v:g}" for v in xy) + ")"


def _solids(scene: SceneSpec) -> dict[str, tuple[str, str, _Solid, str]]:
    """Every object that must not overlap: key → (key path, how messages name it, solid, its value as given)."""
    top, h_top = scene.bench.height, scene.holder_bench().height
    st, sh, v, ho = scene.station, scene.station.sash, scene.vessel, scene.holder
    front = SASH_GAP + max(sh.glass_thickness, SASH_RAIL) + sh.handle_standoff + sh.handle_depth  # handle's front face
    station_top = top + max(st.height, STATION_FLOOR + sh.height + sh.travel)  # the raised sash's top
    half = v.radius + ho.clearance + ho.wall + PLATE_MARGIN
    bx, by = scene.robot.base_xy
    (c, h) = robot_geometry().base_box
    b = scene.bench
    out = {
        "vessel": ("vessel.xy", "the vessel", _Solid(_disc(*v.xy, v.radius), top + STATION_FLOOR,
                                                    top + STATION_FLOOR + v.height), _fmt_xy(v.xy)),
        "holder": ("holder.xy", f"the holder ({2 * half * 1e3:.0f} mm plate)",
                   _Solid(_rect(*ho.xy, ho.yaw, -half, max(half, v.radius + ho.wall + TAG_PLATE_BACK),
                                -max(half, TAG_PLATE_WIDTH / 2), max(half, TAG_PLATE_WIDTH / 2)), h_top,
                          h_top + ho.base_thickness + ho.depth + TAG_PLATE_RISE), _fmt_xy(ho.xy)),
        "station": ("station.front_xy", "the station (enclosure, sash and handle)",
                    _Solid(_rect(*st.front_xy, st.yaw, -front, st.depth, -st.width / 2, st.width / 2), top, station_top),
                    _fmt_xy(st.front_xy)),
        "robot": ("robot.base_xy", f"the Ridgeback ({2 * h[0]:.3g} × {2 * h[1]:.3g} m)",
                  _Solid(_rect(bx, by, scene.robot.base_yaw, c[0] - h[0], c[0] + h[0], c[1] - h[1], c[1] + h[1]),
                         c[2] - h[2], c[2] + h[2]), _fmt_xy(scene.robot.base_xy)),
        "bench": ("bench.center_xy", "the bench",
                  _Solid(_rect(*b.center_xy, 0.0, -b.size_xy[0] / 2, b.size_xy[0] / 2, -b.size_xy[1] / 2,
                               b.size_xy[1] / 2), 0.0, top), _fmt_xy(b.center_xy)),
    }
    for name, bb in scene.benches.items():
        out[f"bench {name}"] = (f"benches.{name}.center_xy", f"bench '{name}'",
                                _Solid(_rect(*bb.center_xy, 0.0, -bb.size_xy[0] / 2, bb.size_xy[0] / 2,
                                             -bb.size_xy[1] / 2, bb.size_xy[1] / 2), 0.0, bb.height),
                                _fmt_xy(bb.center_xy))
    for name, d in scene.docks.items():
        out[f"dock {name}"] = (f"docks.{name}.xy", f"the Ridgeback at dock '{name}'",
                               _Solid(_rect(*d.xy, d.yaw, c[0] - h[0], c[0] + h[0], c[1] - h[1], c[1] + h[1]),
                                      c[2] - h[2], c[2] + h[2]), _fmt_xy(d.xy))
    for name, o in scene.obstacles.items():
        hx, hy, hz = (s / 2 for s in o.size)
        out[f"obstacle {name}"] = (f"obstacles.{name}", f"obstacle '{name}'",
                                   _Solid(_rect(o.xyz[0], o.xyz[1], o.yaw, -hx, hx, -hy, hy), o.xyz[2] - hz,
                                          o.xyz[2] + hz), f"xyz {_fmt_xy(o.xyz)}")
    return out


# ----------------------------------------------------------------------------- scene rules
def _supports(scene: SceneSpec) -> None:
    st, v, ho, b = scene.station, scene.vessel, scene.holder, scene.bench
    c, s = math.cos(st.yaw), math.sin(st.yaw)
    dx, dy = v.xy[0] - st.front_xy[0], v.xy[1] - st.front_xy[1]
    lx, ly = c * dx + s * dy, -s * dx + c * dy  # the vessel in the station frame
    x0, x1, y1 = st.wall + v.radius, st.depth - st.wall - v.radius, st.width / 2 - st.wall - v.radius
    if not (x0 < lx < x1 and abs(ly) < y1):
        raise Invalid("vessel.xy", f"must stand inside the station clear of its walls (station-frame x in "
                                   f"({x0:.3f}, {x1:.3f}) m, |y| < {y1:.3f} m; it is at x {lx:.3f} m, y {ly:.3f} m), "
                                   f"got {_fmt_xy(v.xy)}")
    if abs(v.xy[0] - b.center_xy[0]) > b.size_xy[0] / 2 or abs(v.xy[1] - b.center_xy[1]) > b.size_xy[1] / 2:
        raise Invalid("vessel.xy", f"must lie on the bench (the station's floor stands on it), got {_fmt_xy(v.xy)}")
    if ho.bench is not None and ho.bench not in scene.benches:
        raise Invalid("holder.bench", f"must name a bench of scene.benches ({', '.join(scene.benches) or 'none'}), "
                                      f"got {ho.bench!r}")
    hb, which = scene.holder_bench(), "the bench" if ho.bench is None else f"bench '{ho.bench}'"
    half = v.radius + ho.clearance + ho.wall + PLATE_MARGIN
    over = _overhang(_rect(*ho.xy, ho.yaw, -half, half, -half, half), *hb.center_xy, *hb.size_xy)
    if over > TOLERANCE:
        raise Invalid("holder.xy", f"the holder's {2 * half * 1e3:.0f} mm plate must lie on {which}, it overhangs "
                                   f"{which.replace('the bench', 'the bench edge')} by {over * 1e3:.1f} mm"
                                   f"{'' if ho.bench is None else ' (its edge)'}, got {_fmt_xy(ho.xy)}")


def _overlaps(scene: SceneSpec) -> None:
    """No two objects interpenetrate; the first of each pair (its key path) is the one reported."""
    solids = _solids(scene)
    obstacles = [k for k in solids if k.startswith("obstacle ")]
    benches = [k for k in solids if k.startswith("bench ")]
    pairs = [("holder", "vessel"), ("holder", "station"), *(("holder", o) for o in obstacles),
             *((o, "vessel") for o in obstacles), *((o, "station") for o in obstacles),
             *((r, f) for r in ("robot", *(k for k in solids if k.startswith("dock ")))
               for f in ("bench", *benches, "station", "holder", *obstacles)),
             *((b, f) for b in benches for f in ("bench", "station", "vessel", *benches) if f != b),
             *(("holder", b) for b in benches if b != f"bench {scene.holder.bench}")]
    for a, b in pairs:
        (path, name_a, sa, got), (_, name_b, sb, _) = solids[a], solids[b]
        d = _depth(sa, sb)
        if d > TOLERANCE:
            raise Invalid(path, f"{name_a} overlaps {name_b} by {d * 1e3:.1f} mm, got {got}")


def _rim(scene: SceneSpec) -> None:
    v, ho = scene.vessel, scene.holder
    pads = v.grasp_height - PAD_HALF_HEIGHT
    if ho.depth >= pads:
        raise Invalid("holder.depth", f"the socket rim must stay below the finger pads, whose lower edge is "
                                      f"{pads * 1e3:.1f} mm above the vessel's bottom (vessel.grasp_height "
                                      f"{v.grasp_height} m − half a 21 mm pad), got {ho.depth}")


def _reach(scene: SceneSpec, path: str, what: str, point: np.ndarray, got: str,
           base: tuple[float, float, float] | None = None, where: str = "") -> None:
    x, y, yaw = base if base is not None else (*scene.robot.base_xy, scene.robot.base_yaw)
    shoulder = robot_geometry().shoulder((x, y), yaw)
    d = float(np.linalg.norm(point - shoulder))
    if d > REACH:
        raise Invalid(path, f"{what} is {d:.3f} m from the UR5e's shoulder at {_fmt_xy(tuple(np.round(shoulder, 3)))}"
                            f"{where}, beyond the arm's {REACH:.3f} m reach (TCP included), got {got}")


def _docks(scene: SceneSpec) -> None:
    if "start" in scene.docks:
        raise Invalid("docks.start", "'start' is reserved: it names where the robot starts (robot.base_xy, "
                                     "base_yaw); give this dock another name")


def _grasp_points(scene: SceneSpec) -> None:
    top, v, ho = scene.bench.height, scene.vessel, scene.holder
    h_top = scene.holder_bench().height
    for path, what, point, got in (
            ("vessel.xy", "the vessel's grasp point", np.array([*v.xy, top + STATION_FLOOR + v.grasp_height]),
             _fmt_xy(v.xy)),
            ("holder.xy", "the grasp point over the holder", np.array([*ho.xy, h_top + ho.base_thickness +
                                                                       v.grasp_height]), _fmt_xy(ho.xy))):
        try:
            _reach(scene, path, what, point, got)  # from where the robot starts …
        except Invalid:
            if not any(_within(scene, point, scene.dock_pose(d)) for d in scene.docks):  # … or from some dock
                raise


def _within(scene: SceneSpec, point: np.ndarray, base: tuple[float, float, float]) -> bool:
    return float(np.linalg.norm(point - robot_geometry().shoulder(base[:2], base[2]))) <= REACH


def _home_clear(scene: SceneSpec) -> None:
    if not scene.obstacles:
        return
    r = scene.robot
    balls = robot_geometry().balls(r.home, r.base_xy, r.base_yaw)
    for name, o in scene.obstacles.items():
        R = rotz(o.yaw)
        h = np.array(o.size) / 2
        for ball in balls:
            local = R.T @ (ball.centre - np.array(o.xyz))
            outside = np.maximum(np.abs(local) - h, 0.0)
            dist = float(np.linalg.norm(outside)) if outside.any() else -float(np.min(h - np.abs(local)))
            if dist < ball.radius - TOLERANCE:
                raise Invalid(f"obstacles.{name}", f"the box overlaps the robot's {ball.link} at its home "
                                                   f"configuration by {(ball.radius - dist) * 1e3:.1f} mm, "
                                                   f"got xyz {_fmt_xy(o.xyz)}")


def check_scene(scene: SceneSpec) -> None:
    """Every scene rule (module docstring); raises :class:`Invalid` with a path below ``scene``."""
    _docks(scene)
    _supports(scene)
    _overlaps(scene)
    _rim(scene)
    _grasp_points(scene)
    _home_clear(scene)


# ----------------------------------------------------------------------------- task rules
def _handle_W(scene: SceneSpec, opening: float) -> np.ndarray:
    st, sh = scene.station, scene.station.sash
    x = -SASH_GAP - max(sh.glass_thickness, SASH_RAIL) - sh.handle_standoff - sh.handle_depth / 2
    p = rotz(st.yaw) @ np.array([x, 0.0, STATION_FLOOR + sh.handle_z + opening])
    return p + np.array([*st.front_xy, scene.bench.height])


#: What each vessel step does, as (pick | place, fixture) operations in order.
_VESSEL_OPS = {"grasp_vessel": (("pick", "station"),), "place_in_holder": (("place", "holder"),),
               "return_vessel": (("pick", "holder"), ("place", "station"))}


def _ops(step: Any) -> tuple[tuple[str, str], ...]:
    return ((step.name, step.at),) if step.at is not None else _VESSEL_OPS.get(step.name, ())


def _steps(task: TaskSpec) -> None:
    scene, names, labels = task.scene, [s.name for s in task.steps], list(task.labels)
    sh, v = scene.station.sash, scene.vessel
    needed = max(v.height, v.grasp_height + HANDE_RADIUS) + VESSEL_LIFT  # the lifted vessel's (or gripper's) top
    why = (f"the lifted vessel needs {needed * 1e3:.0f} mm (max of its {v.height} m height and the gripper's top, "
           f"+ {VESSEL_LIFT * 1e3:.0f} mm lift)")
    opening, opened_by = sh.initial_opening, "scene.station.sash.initial_opening"
    vessel = "station"  # where the vessel is: station | hand | holder
    dock = "start"  # where the base stands
    shown = names if labels == names else labels
    for i, (name, step) in enumerate(zip(names, task.steps)):
        at, label = f"steps[{i}]", labels[i]
        if step.to is not None:
            dock = step.to
            continue
        if task.scene.docks:  # without docks the scene's own rule has checked the one place the robot works from
            _reach_at(task, at, step, dock)
        if name in _SASH_STEPS and vessel == "hand":
            raise Invalid(at, f"{name} needs empty fingers, but the vessel is still held after grasp_vessel "
                              f"(place_in_holder comes first), got steps {shown}")
        for op, fixture in _ops(step):
            if fixture == "station":  # the vessel passes the station's opening
                if scene.station.opening_height <= needed:
                    raise Invalid("scene.station.opening_height", f"{label} passes the vessel through the "
                                  f"station's opening: {why}, got {scene.station.opening_height}")
                if opening <= needed:
                    src = ("open_window raises the sash to cartesian.window_opening"
                           if opened_by.startswith("cartesian") else
                           "no open_window comes before it and the sash starts at scene.station.sash.initial_opening"
                           if opened_by.startswith("scene") else "close_window comes before it")
                    raise Invalid(at, f"{label} needs the sash open: {src} = {opening} m, but {why}, got steps "
                                      f"{shown}")
            if op == "place" and vessel != "hand":
                raise Invalid(at, f"{label} needs the vessel in the gripper, but grasp_vessel does not come "
                                  f"before it, got steps {shown}" if step.at is None else
                              f"{label} needs the vessel in the gripper, but it is in the {vessel}, got steps {shown}")
            if op == "pick" and vessel != fixture:
                where = "in the gripper" if vessel == "hand" else f"in the {vessel}"
                raise Invalid(at, f"return_vessel takes the vessel from the holder, but place_in_holder does not come "
                                  f"before it, got steps {shown}" if name == "return_vessel" else
                              f"{label} takes the vessel from the {fixture}, but it is {where}, got steps {shown}")
            vessel = "hand" if op == "pick" else fixture
        if name == "close_window" and opening <= 0.0:
            raise Invalid(at, f"close_window needs an open sash: no open_window comes before it and "
                              f"scene.station.sash.initial_opening is 0, got steps {shown}")
        if name == "open_window":
            opening, opened_by = task.cartesian.window_opening, "cartesian.window_opening"
        elif name == "close_window":
            opening, opened_by = 0.0, "close_window"


def _reach_at(task: TaskSpec, at: str, step: Any, dock: str) -> None:
    """A step works from the dock it runs at: what it touches must be within the arm's reach from there."""
    scene, top, h_top = task.scene, task.scene.bench.height, task.scene.holder_bench().height
    v, ho, sh = scene.vessel, scene.holder, scene.station.sash
    pose, where = scene.dock_pose(dock), f" (from dock '{dock}')" if dock != "start" else " (from where it starts)"
    points = []
    fixtures = {f for _, f in _ops(step)}
    if "station" in fixtures:
        points.append(("the vessel's grasp point", np.array([*v.xy, top + STATION_FLOOR + v.grasp_height])))
    if "holder" in fixtures:
        points.append(("the grasp point over the holder", np.array([*ho.xy, h_top + ho.base_thickness +
                                                                    v.grasp_height])))
    if step.name in _SASH_STEPS:
        for opening in sorted({sh.initial_opening, task.cartesian.window_opening, 0.0}):
            points.append((f"the sash handle raised {opening} m", _handle_W(scene, opening)))
    for what, point in points:
        _reach(scene, at, f"{step.label}: {what}", point, f"steps {task.labels}", pose, where)


def check_task(task: TaskSpec) -> None:
    """Every task rule (module docstring); raises :class:`Invalid` with a path from the task root."""
    travel = task.scene.station.sash.travel
    if task.cartesian.window_opening > travel:
        raise Invalid("cartesian.window_opening", f"must be ≤ the sash travel scene.station.sash.travel {travel} m, "
                                                  f"got {task.cartesian.window_opening}")
    _steps(task)
    if not task.scene.docks and any(s.name in _SASH_STEPS for s in task.steps):  # with docks: per step, above
        sh = task.scene.station.sash
        for opening in sorted({sh.initial_opening, task.cartesian.window_opening, 0.0}):
            try:
                _reach(task.scene, "", f"the sash handle raised {opening} m", _handle_W(task.scene, opening),
                       _fmt_xy(task.scene.station.front_xy))
            except Invalid as exc:
                raise Invalid("scene.station.front_xy", exc.message) from None


def check(task: TaskSpec) -> None:
    """The scene's and the task's rules (a loaded task has passed both already)."""
    try:
        check_scene(task.scene)
    except Invalid as exc:
        raise Invalid(f"scene.{exc.path}", exc.message) from None
    check_task(task)
