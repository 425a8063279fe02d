"""AprilTag 36h11 fiducials: detection (OpenCV's ArUco module), pose by PnP, and a planar fit over views.

Detection is ``cv2.aruco.ArucoDetector`` with the AprilTag corner refinement (the edges fitted
as lines, the corners their intersections). Two facts of this stack (measured,
``tests/test_perception.py``):

* the refinement returns corners half a pixel off OpenCV's convention (pixel centres at
  integers): +0.47 px, +0.51 px on rendered tags of known pose. :func:`detect` removes the
  half pixel, so every corner it returns is in the convention ``cv2.solvePnP`` and the
  intrinsics use;
* on a noisy image the refinement's quad search is slow (≈ 190 ms on 848 × 480 at σ 2 grey
  levels) and finds the same tags after a light Gaussian blur (σ 0.8 px, ≈ 17 ms): the lens's
  own blur is of that order, so the image is blurred first.

Pose: per view, ``cv2.solvePnP`` on every corner of every tag seen (``SOLVEPNP_IPPE_SQUARE``
for a single tag, ``SOLVEPNP_SQPNP`` then an iterative refinement for several), and its RMS
reprojection error; a view beyond the limit is rejected. The accepted views are then fused by
one least-squares fit of the **planar** correction — x, y and the turn about the vertical — of
the object's believed pose: a station or a holder stands on a level bench at a height the map
knows, and the robot's base moves in the plane, so those three are all a docking or placement
error can change. Fitting three parameters instead of six uses that knowledge: the tags'
height in the image fixes their range, the direction a single view measures worst.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import cv2
import numpy as np
from scipy.optimize import least_squares

from executive.sim.tags import DICTIONARY, Tag

__all__ = ["Detection", "View", "PlanarFit", "detect", "project", "view_pose", "fit_planar", "planar", "planar_delta",
           "apply_about", "CORNER_OFFSET", "BLUR_SIGMA", "CORNER_SIGMA"]

CORNER_OFFSET = 0.5  #: px; the AprilTag refinement's corners lie this far right and down of OpenCV's convention
BLUR_SIGMA = 0.8  #: px; the Gaussian blur before detection (module docstring)
#: px; the least a corner's error is taken to be, per image coordinate, when a fit's covariance is estimated from its
#: residual: the renderer puts tag corners on whole pixels (perception.md), which spreads them by 1/√12 px
CORNER_SIGMA = 0.29


@dataclass(frozen=True, slots=True)
class Detection:
    """One tag found in an image: its id and its four outer corners (4, 2) px, in ArUco's order."""

    id: int
    corners: np.ndarray


@dataclass(frozen=True, slots=True, eq=False)
class View:
    """One image's detections with the camera pose the robot believes it was taken from.

    Attributes:
        detections: the tags found.
        X_WC: the optical frame in the (believed) world, (4, 4): kinematics of the measured joints and
            the calibrated camera mount.
        K: the intrinsic matrix, (3, 3).
    """

    detections: tuple[Detection, ...]
    X_WC: np.ndarray
    K: np.ndarray


_DETECTORS: dict[int, "cv2.aruco.ArucoDetector"] = {}


def _detector() -> "cv2.aruco.ArucoDetector":
    key = 0
    if key not in _DETECTORS:
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_APRILTAG
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, DICTIONARY))
        _DETECTORS[key] = cv2.aruco.ArucoDetector(dictionary, params)
    return _DETECTORS[key]


def detect(rgb: np.ndarray, ids: Sequence[int] | None = None) -> tuple[Detection, ...]:
    """The AprilTags in an RGB image (H, W, 3) uint8, corners in OpenCV's pixel convention; only ``ids`` if given."""
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    gray = cv2.GaussianBlur(gray, (0, 0), BLUR_SIGMA)
    corners, found, _ = _detector().detectMarkers(gray)
    if found is None:
        return ()
    want = None if ids is None else set(int(i) for i in ids)
    out = []
    for c, i in zip(corners, found.ravel()):
        if want is None or int(i) in want:
            out.append(Detection(int(i), c.reshape(4, 2).astype(float) - CORNER_OFFSET))
    return tuple(sorted(out, key=lambda d: d.id))


def project(K: np.ndarray, X_CW: np.ndarray, P_W: np.ndarray) -> np.ndarray:
    """World points (n, 3) in the image (n, 2) px of a pinhole ``K`` whose world-to-camera transform is ``X_CW``."""
    Pc = P_W @ X_CW[:3, :3].T + X_CW[:3, 3]
    return (Pc[:, :2] / Pc[:, 2:3]) * (K[0, 0], K[1, 1]) + (K[0, 2], K[1, 2])


def _points(view: View, tags: Mapping[int, Tag]) -> tuple[np.ndarray, np.ndarray]:
    """(object-frame corners (n, 3), their image points (n, 2)) of the known tags of a view."""
    obj, img = [], []
    for d in view.detections:
        if d.id in tags:
            obj.append(tags[d.id].corners())
            img.append(d.corners)
    if not obj:
        return np.empty((0, 3)), np.empty((0, 2))
    return np.concatenate(obj), np.concatenate(img)


def view_pose(view: View, tags: Mapping[int, Tag]) -> tuple[np.ndarray | None, float, int]:
    """One view's 6-DoF pose of the object (from its tags) in the believed world: ``(X_WO, RMS px, tags used)``;
    ``(None, inf, 0)`` when no known tag is seen."""
    obj, img = _points(view, tags)
    n = len(obj) // 4
    if n == 0:
        return None, math.inf, 0
    K = view.K
    if n == 1:  # IPPE for a square: the corners in the tag's own frame, in ArUco's order
        tag = tags[next(d.id for d in view.detections if d.id in tags)]
        h = tag.size / 2
        square = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
        ok, rvec, tvec = cv2.solvePnP(square, img, K, None, flags=cv2.SOLVEPNP_IPPE_SQUARE)
        X_OT = tag.X_OT
    else:
        ok, rvec, tvec = cv2.solvePnP(obj, img, K, None, flags=cv2.SOLVEPNP_SQPNP)
        if ok:
            ok, rvec, tvec = cv2.solvePnP(obj, img, K, None, rvec, tvec, useExtrinsicGuess=True,
                                          flags=cv2.SOLVEPNP_ITERATIVE)
        X_OT = np.eye(4)
    if not ok:
        return None, math.inf, n
    X_CT = np.eye(4)
    X_CT[:3, :3], X_CT[:3, 3] = cv2.Rodrigues(rvec)[0], tvec.ravel()
    X_CO = X_CT @ np.linalg.inv(X_OT)
    proj = project(K, X_CO, obj)  # object frame → camera
    rms = float(np.sqrt(np.mean(np.sum((proj - img) ** 2, axis=1))))
    return view.X_WC @ X_CO, rms, n


def planar(dx: float, dy: float, dyaw: float) -> np.ndarray:
    """A planar motion of the world: turn ``dyaw`` (rad) about the vertical, then shift (dx, dy) (m), (4, 4)."""
    c, s = math.cos(dyaw), math.sin(dyaw)
    T = np.eye(4)
    T[:2, :2] = ((c, -s), (s, c))
    T[:2, 3] = (dx, dy)
    return T


def planar_delta(X_a: np.ndarray, X_b: np.ndarray) -> tuple[float, float, float]:
    """The planar motion T with ``X_b ≈ T · X_a`` (dx, dy m, dyaw rad), read off the two poses' x-y parts."""
    T = X_b @ np.linalg.inv(X_a)
    return float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0])


@dataclass(frozen=True, slots=True)
class PlanarFit:
    """The fused estimate of an object's pose.

    Attributes:
        X_WO: the object's pose in the (believed) world, (4, 4): the prior moved by ``correction``.
        correction: (dx m, dy m, dyaw rad), the planar motion from the prior to the estimate (about the world's
            vertical through the world origin: ``X_WO = planar(*correction) · prior``).
        rms_px: RMS reprojection error of the fit over every corner used.
        tags: distinct tags used; views: views accepted; rejected: views rejected (reprojection too large).
        view_rms_px: each view's own 6-DoF PnP reprojection error (rejected ones included).
        offset: (dx m, dy m, dyaw rad), the same estimate as a turn about the object's own vertical axis and a
            shift: the parameters the views were fitted in.
        covariance: (3, 3), of ``offset``: the fit's Gauss–Newton covariance, its residual's variance per image
            coordinate (at least :data:`CORNER_SIGMA`²) times (JᵀJ)⁻¹; with ``turn=False`` the turn was not
            fitted, and its variance is infinite. It measures what the views' geometry determines (tags close
            together fix a turn poorly), not a bias they share.
    """

    X_WO: np.ndarray
    correction: tuple[float, float, float]
    rms_px: float
    tags: int
    views: int
    rejected: int
    view_rms_px: tuple[float, ...]
    offset: tuple[float, float, float]
    covariance: np.ndarray


def fit_planar(views: Sequence[View], tags: Mapping[int, Tag], X_WO_prior: np.ndarray, *,
               max_reprojection_px: float, turn: bool = True) -> PlanarFit | None:
    """Fuse the views into one planar estimate of the object's pose (module docstring); ``None``: no usable view.

    The correction is solved about the object's own origin (so its turn does not swing a far-away
    point) and reported as the equivalent motion of the world. ``turn=False`` keeps the prior's
    heading and fits the shift alone: for tags too close together to fix a turn (two tags 44 mm
    apart resolve it to ≈ 0.5°) on an object whose turn does not matter (a round socket).
    """
    accepted: list[tuple[View, np.ndarray, np.ndarray]] = []
    rms_all, rejected, seen = [], 0, set()
    starts = []
    for v in views:
        X, rms, n = view_pose(v, tags)
        if X is None and n == 0:
            continue
        rms_all.append(rms)
        if X is None or rms > max_reprojection_px:
            rejected += 1
            continue
        obj, img = _points(v, tags)
        accepted.append((v, obj, img))
        seen |= {d.id for d in v.detections if d.id in tags}
        starts.append(X)
    if not accepted:
        return None
    # start from the mean planar offset of the per-view estimates, about the object's origin
    local = [_about(X_WO_prior, X) for X in starts]
    x0 = np.mean(np.array(local), axis=0)
    if not turn:
        x0 = x0[:2]
    X_CWs = [np.linalg.inv(v.X_WC) for v, _, _ in accepted]

    def residuals(p: np.ndarray) -> np.ndarray:
        X = apply_about(X_WO_prior, p if turn else (p[0], p[1], 0.0))
        out = []
        for (v, obj, img), X_CW in zip(accepted, X_CWs):
            P_W = obj @ X[:3, :3].T + X[:3, 3]
            out.append((project(v.K, X_CW, P_W) - img).ravel())
        return np.concatenate(out)

    sol = least_squares(residuals, x0, method="lm", x_scale=0.01)
    X_WO = apply_about(X_WO_prior, sol.x if turn else (sol.x[0], sol.x[1], 0.0))
    rms = float(np.sqrt(np.mean(np.sum(sol.fun.reshape(-1, 2) ** 2, axis=1))))  # per corner: √(mean du² + dv²)
    offset = (float(sol.x[0]), float(sol.x[1]), float(sol.x[2]) if turn else 0.0)
    return PlanarFit(X_WO, planar_delta(X_WO_prior, X_WO), rms, len(seen), len(accepted), rejected, tuple(rms_all),
                     offset, _covariance(sol.jac, sol.fun, turn))


def _covariance(J: np.ndarray, r: np.ndarray, turn: bool) -> np.ndarray:
    """(3, 3) covariance of a least-squares fit's parameters (:attr:`PlanarFit.covariance`)."""
    m, n = J.shape
    s2 = max(float(r @ r) / max(m - n, 1), CORNER_SIGMA ** 2)
    C = np.full((3, 3), 0.0)
    C[:n, :n] = s2 * np.linalg.pinv(J.T @ J)
    if not turn:
        C[2, 2] = math.inf
    return C


def _about(X_prior: np.ndarray, X: np.ndarray) -> tuple[float, float, float]:
    """(dx, dy, dyaw) moving ``X_prior`` to ``X`` (x-y parts), turning about the prior's own origin."""
    dyaw = math.atan2(*(lambda R: (R[1, 0], R[0, 0]))(X[:3, :3] @ X_prior[:3, :3].T))
    return float(X[0, 3] - X_prior[0, 3]), float(X[1, 3] - X_prior[1, 3]), dyaw


def apply_about(X_prior: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The prior turned by p[2] about its own vertical axis and shifted by (p[0], p[1])."""
    dx, dy, dyaw = p
    X = X_prior.copy()
    c, s = math.cos(dyaw), math.sin(dyaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    X[:3, :3] = Rz @ X_prior[:3, :3]
    X[0, 3] += dx
    X[1, 3] += dy
    return X
