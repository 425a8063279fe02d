"""Looking before working: the ``localise`` and ``find_vessel`` sub-states.

A lab's mobile manipulator docks with centimetre error, so before it works at a fixture it
looks: a planned move of the wrist camera to a look pose, one or more images, the fixture's
AprilTags (:mod:`executive.perception.fiducials`) and, from them, the fixture's planar pose in
the robot's frame. The belief takes it (:class:`~executive.execution.belief.Belief`): the
first fixture seen at a dock (the station, or after a drive to a bench without one the holder)
corrects where the robot thinks its base stands, and with it the bench; a holder seen after the
station corrects its own place. With the vessel in hand the held vessel's liquid, rim and outline
hide tags (:mod:`executive.perception.occlusion`): cut detections are dropped, the look poses that
keep the tags clear are tried first, and those keep the vessel above the bench. Before it
takes the vessel from the station it finds it in a depth image
(:mod:`executive.perception.vessel`).

``localise`` opens every step: it localises what this step and the later ones work at
(the station, the holder) unless it already has at this dock, so a task looks once, on
arrival, with an empty hand; the later steps' ``localise`` is an instant no-op.

Look poses are chosen in the believed cell, then planned and collision-checked like any
transit (after a drive, until a fixture is seen, in a cell widened by the odometry's spread,
narrowed if it leaves no look pose: :meth:`~executive.execution.episode.Episode.cell_margin`),
and a look is a side trip: the arm goes back to where it was, so the step plans on from there as
it would without looking. The look poses: the camera (beside the Hand-E,
:mod:`executive.sim.camera`) stands ``standoff`` metres in front of the tags, below (the header's) or above (the holder's) them so that they are
seen at an angle — the tags' height in the image then fixes their range, which a head-on view
measures worst — and looks at their centre; with the vessel in the fingers the tool stays
level (the vessel upright) and the tags are seen below the optical axis. Each further view is a
short sideways line from the first.

Failures are ``not_localised`` (no look pose the arm reaches, too few tags, a reprojection
error or a correction beyond the task's limits: the figures in the detail) and
``vessel_not_found``. The metrics report tags seen, the reprojection error, the correction
applied and — for the report only, never for a decision — the judges' residual against the
world (:meth:`~executive.execution.judges.Judge.belief_error`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from executive.execution.episode import Episode
from executive.outcome import Outcome, Reason
from executive.perception.fiducials import View, detect, fit_planar
from executive.perception.occlusion import Silhouette, silhouette, tags_hidden, unhidden
from executive.perception.vessel import find_vessel as fit_vessel
from executive.robot import CAMERA_FRAME, TCP_FRAME
from executive.sim.tags import Tag, holder_tags, station_tags

__all__ = ["localise", "localise_station", "localise_holder", "find_vessel", "look_pose", "harmful", "held_silhouette",
           "capture_tags", "look_until_fitted", "TagGroup",
           "tag_groups", "look_sets", "vessel_looks", "fit_vessel_in", "fit_group"]

STANDOFFS = (0.30, 0.36, 0.42, 0.26)  #: m; camera to tags, tried in order until the arm reaches one
INSIDE_STANDOFFS = (0.62, 0.68, 0.56)  #: m; … to the back wall's, from outside the opening
VIEW_SHIFT = 0.08  #: m; the views' sideways spacing (their corner errors are then independent)
FRONT_BELOW = (0.12, 0.08, 0.16)  #: m; the camera stands this far below the header's tags (tried in order)
HOLDER_ABOVE = (0.20, 0.16, 0.24)  #: m; … and above the holder's: steeply (45°), so that a vertical error of the
#: camera's pose (its hand-eye calibration) counts once, not cot(elevation) times, in the tags' range
HOLDER_STANDOFFS = (0.20, 0.24, 0.17)  #: m; … and in front of them
HOLDER_LEVEL = (0.09, 0.06, 0.12, 0.03, 0.0)  #: m; … above them with the vessel in the fingers: the view stays level,
#: and the vessel's rim stands below the optical axis, so the lower views keep the tags clear of it (:func:`_hidden`)
INSIDE_LEVEL = (0.0, 0.05)  #: m; … and level with (or a little above) the back wall's, seen through the opening
VESSEL_LOOK = ((0.24, 0.13), (0.28, 0.16), (0.20, 0.10))  #: m; (back, up) from the vessel's centre for its look
#: What a look's move may do that ends the look: no other look pose undoes it. A collision the judges saw (the
#: robot or the held vessel struck the cell) does too (:func:`harmful`); the robot's own stop on a contact it
#: still feels is its own judgement, and the next look pose is tried.
HARM = (Reason.SPILL_RISK, Reason.GLASS_OVERLOAD, Reason.GRASP_LOST)
SETTLE = 0.15  #: s; the arm holds this long at a look pose before the image (its tracking settles to µm)
LOOKS = 5  #: look pose sets with images a fixture's group is given before it is not localised
CUT_MARGIN = 3.0  #: px; a tag seen this close to the held vessel's silhouette is dropped: its corners may be the rim's
ABOVE_BENCH = 0.02  #: m; with the vessel in hand a look keeps its bottom this far above the fixture's bench top: until
#: the look, where the bench stands is known only as well as the odometry after a drive (35–70 mm off on 3.5 m)
CLEAR_MARGIN = 10.0  #: px; with the vessel in hand, look poses whose tags are all predicted this clear of it go first




@dataclass(frozen=True, slots=True)
class TagGroup:
    """Tags seen together from one look: which, the fixture's believed frame, the look's geometry."""

    fixture: str
    tags: dict[int, Tag]
    X_WO: np.ndarray
    centre: np.ndarray  #: the tags' centre in the believed world
    normal: np.ndarray  #: horizontal, out of the printed faces (towards the robot)
    heights: tuple[float, ...]  #: camera height offsets to try (m)
    standoffs: tuple[float, ...]  #: camera distances to try (m)


def tag_groups(ep: Episode, fixture: str) -> list[TagGroup]:
    """The tag groups of a fixture, in the order to try: the station's front ones while the believed sash
    leaves them clear, else those inside, seen through the opening."""
    L = ep.layout
    if fixture == "holder":
        X = L.X_WH
        level = ep.vessel_in_hand
        sets = [("holder", list(holder_tags(L.spec)), HOLDER_LEVEL if level else HOLDER_ABOVE,
                 STANDOFFS if level else HOLDER_STANDOFFS)]
    else:
        X = L.X_WS
        all_tags = station_tags(L.spec)
        sh = L.spec.station.sash
        sash_top = 0.010 + sh.height + ep.belief.sash_opening  # station frame (the floor plate is 10 mm)
        sash_bottom = 0.010 + ep.belief.sash_opening
        front = [t for t in all_tags if t.group == "front" and t.X_OT[2, 3] - t.size / 2 > sash_top + 0.005]
        inside = [t for t in all_tags if t.group == "inside" and t.X_OT[2, 3] + t.size / 2 < sash_bottom - 0.005]
        sets = [(n, g, h, d) for n, g, h, d in (("front", front, tuple(-z for z in FRONT_BELOW), STANDOFFS),
                                                ("inside", inside, INSIDE_LEVEL, INSIDE_STANDOFFS)) if g]
    out = []
    for _, tags, heights, standoffs in sets:
        Xs = [X @ t.X_OT for t in tags]
        centre = np.mean([x[:3, 3] for x in Xs], axis=0)
        n = Xs[0][:3, 2].copy()
        n[2] = 0.0
        out.append(TagGroup(fixture, {t.id: t for t in tags}, X, centre, n / np.linalg.norm(n), heights, standoffs))
    return out


def look_pose(target: np.ndarray, eye: np.ndarray, *, level: bool) -> np.ndarray:
    """The camera's optical frame (OpenCV's) at ``eye`` looking at ``target`` — horizontally if ``level`` —,
    image down as close to world down as the view allows, (4, 4)."""
    z = np.asarray(target, float) - np.asarray(eye, float)
    if level:
        z[2] = 0.0
    z /= np.linalg.norm(z)
    down = np.array([0.0, 0.0, -1.0])
    y = down - (down @ z) * z
    y /= np.linalg.norm(y)
    X = np.eye(4)
    X[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    X[:3, 3] = eye
    return X


def _camera_in_tcp(ep: Episode) -> np.ndarray:
    """The calibrated camera mount: the optical frame in the TCP frame, (4, 4) (from the kinematic model)."""
    q = ep.q_hold
    X_T, X_C = np.eye(4), np.eye(4)
    X_T[:3, 3], X_T[:3, :3] = ep.kin.fk(q, TCP_FRAME)
    X_C[:3, 3], X_C[:3, :3] = ep.kin.fk(q, CAMERA_FRAME)
    return np.linalg.inv(X_T) @ X_C


def _tcp_for(ep: Episode, X_WC: np.ndarray) -> np.ndarray:
    return X_WC @ np.linalg.inv(_camera_in_tcp(ep))


def harmful(out: Outcome) -> bool:
    """Does a look's outcome end the look (:data:`HARM`, or a collision the judges saw: its ``contact_a``)?"""
    return out.reason in HARM or (out.reason is Reason.COLLISION and "contact_a" in out.metrics)


def held_silhouette(ep: Episode, X_WC: np.ndarray) -> Silhouette | None:
    """The held vessel's image from a camera pose, as the robot believes its grasp and the fill; None with an
    empty hand (:mod:`executive.perception.occlusion`)."""
    if not ep.vessel_in_hand:
        return None
    held = ep.held_vessel()
    X_WT = X_WC @ np.linalg.inv(_camera_in_tcp(ep))
    return silhouette(ep.robot.camera.intrinsics.K, X_WC, X_WT @ held.X_TB, held.radius, held.height,
                      ep.task.scene.vessel.fill_height)


def _hidden(ep: Episode, g: TagGroup, X_WT: np.ndarray) -> int:
    """How many of a group's tags a look from TCP pose ``X_WT`` would not see whole: cut by the held vessel or out
    of the image, from where the robot believes the tags are."""
    X_WC = X_WT @ _camera_in_tcp(ep)
    intr = ep.robot.camera.intrinsics
    corners = [t.corners() @ g.X_WO[:3, :3].T + g.X_WO[:3, 3] for t in g.tags.values()]
    return tags_hidden(intr.K, X_WC, held_silhouette(ep, X_WC), corners, CLEAR_MARGIN, size=(intr.width, intr.height))


def capture_tags(ep: Episode, ids) -> tuple[View, float, int]:
    """Hold still, take an image, find the tags: the view (with the camera pose the robot believes), the wall
    time spent on the image (s) and how many tags found were dropped as cut by the held vessel."""
    ep.hold(SETTLE)
    cam = ep.robot.camera
    t0 = time.perf_counter()
    frame = cam.capture()
    X_WC = ep.fk_measured(CAMERA_FRAME)
    found = detect(frame.rgb, ids)
    dets = unhidden(found, held_silhouette(ep, X_WC), CUT_MARGIN)
    spent = time.perf_counter() - t0
    ep.perception_time += spent
    return View(dets, X_WC, cam.intrinsics.K), spent, len(found) - len(dets)


def look_sets(ep: Episode, g: TagGroup) -> list[list[np.ndarray]]:
    """The TCP poses (4, 4) of a group's views, one list per standoff and height, in the order to try them: with
    the vessel in hand, those from which every tag is predicted clear of it first (:func:`_hidden`)."""
    level = ep.vessel_in_hand
    lateral = np.cross(np.array([0.0, 0.0, 1.0]), g.normal)
    n = ep.task.perception.views
    shifts = [(k - (n - 1) / 2) * VIEW_SHIFT for k in range(n)]
    out = []
    for d in g.standoffs:
        for h in g.heights:
            eyes = [g.centre + d * g.normal + h * np.array([0.0, 0.0, 1.0]) + s * lateral for s in shifts]
            out.append([_tcp_for(ep, look_pose(g.centre + s * lateral, e, level=level)) for e, s in zip(eyes, shifts)])
    if level:
        top = (ep.layout.spec.holder_bench() if g.fixture == "holder" else ep.layout.spec.bench).height
        bottom = ep.held_vessel().X_TB
        out = [poses for poses in out if min((X @ bottom)[2, 3] for X in poses) >= top + ABOVE_BENCH]
        out.sort(key=lambda poses: sum(_hidden(ep, g, X) for X in poses) > 0)  # stable: the order above otherwise
    return out


def vessel_looks(ep: Episode) -> list[np.ndarray]:
    """The TCP poses (4, 4) from which the camera looks at the free vessel, in the order to try them."""
    v = ep.task.scene.vessel
    prior = np.array(ep.belief.vessel_W if ep.belief.vessel_W is not None else ep.layout.vessel_home_W)
    centre = prior + np.array([0.0, 0.0, v.height / 2])
    back = -ep.geometry.approach
    return [_tcp_for(ep, look_pose(centre, centre + d * back + h * np.array([0.0, 0.0, 1.0]), level=False))
            for d, h in VESSEL_LOOK]


def fit_vessel_in(ep: Episode, frame, X_WC: np.ndarray):
    """The vessel fitted in a capture's depth image (None: not found), searched around where it is believed."""
    v, p = ep.task.scene.vessel, ep.task.perception
    prior = np.array(ep.belief.vessel_W if ep.belief.vessel_W is not None else ep.layout.vessel_home_W)
    cam = ep.robot.camera
    return fit_vessel(frame.depth, cam.intrinsics.K, X_WC, prior_xy=prior[:2], floor_z=prior[2], radius=v.radius,
                      height=v.height, search_radius=p.vessel_search_radius, rng=ep.streams.perception)


def look_until_fitted(ep: Episode, g: TagGroup, fit: Callable[[list[View], float], Outcome]) -> Outcome:
    """Move to the look poses of a group, take its images and ``fit`` them (views, perception wall time → the
    look's outcome), until a fit succeeds: while too few tags are seen whole (the held vessel cut them, or a
    drive's docking error put them out of the image) or the fit is refused, the next look pose adds its views,
    at most :data:`LOOKS` sets with images; every view with a whole tag is fitted. A move that harms the cell or
    the held vessel (:func:`harmful`) ends it."""
    need = min(ep.task.perception.min_tags, len(g.tags))
    tried, looked, failures, cut_total, kept, spent_total = 0, 0, [], 0, [], 0.0
    for poses in look_sets(ep, g):
        if looked >= LOOKS:
            break
        out = ep.reach(poses[0])
        tried += 1
        if not out.success:
            failures.append(out)
            continue
        views, cut, spent = [], 0, 0.0
        for k, X in enumerate(poses):
            moved = ep.move(X)  # in joint space (upright with a vessel): the next view 8 cm on is ≈ 1 s away, on a TCP line 2
            if harmful(moved):  # what happened to the cell or the held vessel on the way is the step's verdict
                return moved
            if not moved.success:
                if k == 0:
                    failures.append(moved)
                    break
                continue  # the other views still count
            v, dt, n_cut = capture_tags(ep, list(g.tags))
            views.append(v)
            spent += dt
            cut += n_cut
        cut_total += cut
        spent_total += spent
        if not views:
            continue
        looked += 1
        kept += [v for v in views if v.detections]  # every whole tag seen so far is a measurement: all are fitted
        seen = {d.id for v in kept for d in v.detections}
        if len(seen) < need:
            failures.append(Outcome.fail(Reason.NOT_LOCALISED, f"{len(seen)} of the {g.fixture}'s {len(g.tags)} tags "
                                         f"seen whole in {len(kept)} view(s), {cut_total} more cut by the held vessel"))
            continue
        out = fit(kept, spent_total)
        if out.success:
            return Outcome.ok(out.detail, **{**out.metrics, "looks": looked, "tags_cut": cut_total})
        failures.append(out)
    why = failures[-1] if failures else Outcome.fail(Reason.NO_PLAN, "no look pose")
    if why.reason is Reason.NOT_LOCALISED:
        return Outcome.fail(Reason.NOT_LOCALISED, f"{why.detail} (the last of {looked} look(s), {tried} pose(s) "
                            f"tried, {cut_total} tags cut by the held vessel)", **why.metrics)
    return Outcome.fail(Reason.NOT_LOCALISED, f"no look pose at the {g.fixture}'s tags the arm reaches "
                                              f"({tried} tried; last: {why.reason.value}: {why.detail})", unreached=tried)


def fit_group(ep: Episode, g: TagGroup, views: list[View]):
    """The fixture's planar pose (shift and turn) from a group's views (None: none usable):
    :func:`~executive.perception.fiducials.fit_planar`."""
    return fit_planar(views, g.tags, g.X_WO, max_reprojection_px=ep.task.perception.max_reprojection_px)


def _localise_fixture(ep: Episode, fixture: str) -> Outcome:
    p = ep.task.perception
    groups = tag_groups(ep, fixture)
    if not groups:
        return Outcome.fail(Reason.NOT_LOCALISED, f"none of the {fixture}'s tags can be seen with the sash at "
                                                  f"{ep.belief.sash_opening * 1e3:.0f} mm (believed)")
    t0 = ep.robot.time()
    last: Outcome | None = None
    for g in groups:
        def take(views: list[View], spent: float, g: TagGroup = g) -> Outcome:
            """Fit a set of views and, if the fit is within the task's limits, put it in the belief."""
            fit = fit_group(ep, g, views)
            seen = sorted({d.id for v in views for d in v.detections})
            common = {"tags_seen": len(seen), "views": len(views), "look_s": ep.robot.time() - t0,
                      "perception_wall_s": spent}
            if fit is None or fit.tags < min(p.min_tags, len(g.tags)):
                rms = "" if fit is None else f", reprojection {fit.rms_px:.2f} px"
                return Outcome.fail(Reason.NOT_LOCALISED, f"{len(seen)} of the {fixture}'s {len(g.tags)} tags seen in "
                                    f"{len(views)} view(s){rms} (need {min(p.min_tags, len(g.tags))}, views within "
                                    f"{p.max_reprojection_px:.1f} px)", **common)
            dx, dy, dyaw = fit.correction
            shift = math.hypot(dx, dy)
            # how far the fixture itself was seen from where it was believed: the correction's own shift is a motion
            # of the world about its origin, and 3.9 m from it (a bench the robot drove to) a 3° turn adds 0.2 m
            moved = float(np.hypot(*(fit.X_WO[:2, 3] - g.X_WO[:2, 3])))
            common.update(reprojection_px=fit.rms_px, views_rejected=fit.rejected, correction_mm=shift * 1e3,
                          correction_dx_mm=dx * 1e3, correction_dy_mm=dy * 1e3, correction_deg=math.degrees(dyaw),
                          moved_mm=moved * 1e3)
            if fit.rms_px > p.max_reprojection_px or moved > p.max_correction or abs(dyaw) > p.max_correction_rad:
                return Outcome.fail(Reason.NOT_LOCALISED, f"the {fixture} seen {moved * 1e3:.1f} mm and "
                                    f"{math.degrees(dyaw):.2f}° off the map with {fit.rms_px:.2f} px reprojection "
                                    f"(limits {p.max_correction * 1e3:.0f} mm, {p.max_correction_deg:.0f}°, "
                                    f"{p.max_reprojection_px:.1f} px)", **common)
            note = ""
            if fixture == "station" or not ep.belief.localised:
                # the first fixture seen at a dock locates the base: what it was seen moved by is the docking
                # error, and the bench it stands on (and every fixture on it) moved with it in the robot's eyes
                applied = ep.belief.locate_base(fit, g.X_WO, ep.robot.time(), seen=fixture)
                if applied != fit.correction:  # weighed against what the odometry kept (after a drive)
                    common.update(applied_dx_mm=applied[0] * 1e3, applied_dy_mm=applied[1] * 1e3,
                                  applied_deg=math.degrees(applied[2]))
                    note = (f"; weighed against the odometry, the base corrected by {math.degrees(-applied[2]):+.2f}° "
                            f"(the fit alone: {math.degrees(-dyaw):+.2f}°)")
            else:
                ep.belief.place_holder(fit.X_WO, fit.correction, ep.robot.time())
            err = ep.judge.belief_error(ep.layout)
            residual = {f"residual_{k}": v for k, v in err.items() if k.startswith(fixture)}
            return Outcome.ok(f"{fixture} from {fit.tags} tags in {len(views)} view(s): moved {dx * 1e3:+.1f}, "
                              f"{dy * 1e3:+.1f} mm, {math.degrees(dyaw):+.2f}°, reprojection {fit.rms_px:.2f} px{note}",
                              **common, **residual)

        out = look_until_fitted(ep, g, take)
        if out.success or harmful(out):
            return out
        last = out
    return last


def localise_station(ep: Episode) -> Outcome:
    return _localise_fixture(ep, "station")


def localise_holder(ep: Episode) -> Outcome:
    return _localise_fixture(ep, "holder")


def localise(ep: Episode) -> Outcome:
    """Localise every fixture this step and the later ones up to the next drive work at that is not yet localised
    at this dock."""
    if not ep.task.perception.localise:
        return Outcome.ok("localisation off: the robot trusts the map", localised=0)
    steps, labels = ep.task.steps, ep.task.labels
    here = labels.index(ep.step_name) if ep.step_name in labels else 0
    wanted: list[str] = []
    for k, step in enumerate(steps[here:]):
        if step.to is not None and k > 0:
            break  # what is worked at after the next drive is looked at from where that drive ends
        for f in step.fixtures:
            if f not in wanted:
                wanted.append(f)
    wanted.sort(key=lambda f: f != "station")  # the station first: it corrects the base the rest is seen from
    todo = [f for f in wanted if f not in ep.belief.localised]
    if not todo:
        return Outcome.ok("already localised here", localised=0)
    metrics: dict = {"localised": len(todo)}
    details = []
    q0 = ep.q_hold.copy()
    for f in todo:
        widened = margin = ep.cell_margin()
        out = _localise_fixture(ep, f)
        while not out.success and "unreached" in out.metrics and margin > 0.0:  # the widened cell left no pose
            margin = ep.narrow_cell_margin()
            out = _localise_fixture(ep, f)
        if widened > 0.0:
            metrics[f"{f}.cell_margin_mm"] = margin * 1e3
        metrics.update({f"{f}.{k}": v for k, v in out.metrics.items()})
        if not out.success:
            return Outcome.fail(out.reason, out.detail, **metrics)
        details.append(out.detail)
    back = _return(ep, q0)
    if not back.success:
        return Outcome.fail(back.reason, f"back from the look: {back.detail}", **metrics)
    return Outcome.ok("; ".join(details), **metrics)


def _return(ep: Episode, q0: np.ndarray) -> Outcome:
    """A look is a side trip: the arm goes back to where it was, so the step plans on as it would have."""
    if float(np.max(np.abs(ep.q_hold - q0))) < 1e-6:
        return Outcome.ok()
    if not ep.vessel_in_hand:
        return ep.transit(q_goal=q0)
    X = np.eye(4)
    X[:3, 3], X[:3, :3] = ep.kin.fk(q0)
    back = ep.carry(X)  # with the vessel in hand, upright all the way back, if the upright slice joins them
    if back.success or back.reason not in (Reason.IK_UNREACHABLE, Reason.NO_PLAN, Reason.INVALID_GOAL):
        return back
    return Outcome.ok(f"the step plans on from the look pose: no upright way back ({back.reason.value})")


def find_vessel(ep: Episode) -> Outcome:
    """Look at the vessel in the station and put the belief's vessel where the depth image shows it."""
    p = ep.task.perception
    if not p.localise:
        return Outcome.ok("localisation off: the vessel is where the map puts it")
    v = ep.task.scene.vessel
    prior = np.array(ep.belief.vessel_W if ep.belief.vessel_W is not None else ep.layout.vessel_home_W)
    t0 = ep.robot.time()
    q0 = ep.q_hold.copy()
    failures = []
    for X in vessel_looks(ep):
        out = ep.transit(X)
        if not out.success:
            failures.append(out)
            continue
        ep.hold(SETTLE)
        w0 = time.perf_counter()
        frame = ep.robot.camera.capture()
        fit = fit_vessel_in(ep, frame, ep.fk_measured(CAMERA_FRAME))
        spent = time.perf_counter() - w0
        ep.perception_time += spent
        m = {"look_s": ep.robot.time() - t0, "perception_wall_s": spent}
        if fit is None:
            return Outcome.fail(Reason.VESSEL_NOT_FOUND, f"no {v.radius * 2e3:.0f} mm vessel within "
                                f"{p.vessel_search_radius * 1e3:.0f} mm of where it should stand in the depth image",
                                **m)
        bottom = np.array([fit.xy[0], fit.xy[1], prior[2]])
        shift = bottom[:2] - prior[:2]
        ep.belief.see_vessel(bottom, ep.robot.time(), correction=(float(shift[0]), float(shift[1]), 0.0))
        err = ep.judge.belief_error(ep.layout, vessel_W=bottom)
        m.update(points=fit.inliers, fit_rms_mm=fit.rms * 1e3, correction_mm=float(np.hypot(*shift)) * 1e3,
                 residual_vessel_error_mm=err["vessel_error_mm"])
        back = _return(ep, q0)
        if not back.success:
            return Outcome.fail(back.reason, f"back from the look: {back.detail}", **m)
        return Outcome.ok(f"vessel {float(np.hypot(*shift)) * 1e3:.1f} mm from where it was believed, "
                          f"{fit.inliers} points, fit {fit.rms * 1e3:.2f} mm rms", **m)
    last = failures[-1]
    return Outcome.fail(Reason.VESSEL_NOT_FOUND, f"no look at the vessel the arm reaches ({len(failures)} tried; "
                                                 f"last: {last.reason.value}: {last.detail})")
