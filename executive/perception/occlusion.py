"""What the held vessel hides from the wrist camera: its liquid, its rim and its outline.

With the vessel in the fingers, the camera beside the Hand-E sees the vessel at the bottom of
its image, always at the same place (the vessel is rigid with the camera), and a look at a
fixture's tags from a level tool sees the tags below the optical axis too. A tag the vessel
crosses is still found by the detector, but with corners on the vessel instead of on the tag's
border: a fit through them put a holder 58 and 175 mm off the map, and a tag cut through its
code is not found at all.

What the glass hides (the optics of a thin clean wall): a ray that enters the open mouth and
leaves through one wall of borosilicate (n ≈ 1.47, ≈ 2 mm) at moderate incidence is displaced
by t·sin(θ − θ′)/cos θ′, 0.4 mm at 30°: a tag seen over the liquid through the far wall keeps
its corners to about half a pixel at 0.3 m. A ray through the liquid is bent by its surface
and meniscus, and one that grazes a wall (the vessel's outline) or meets the rim's edge is
not a straight line at all. So the silhouette model has three parts, all predicted from the
grasp the robot believes:

* the liquid column: the cylinder from the bottom to the fill height, whose image (the hull of
  its two end circles projected through the pinhole: the image of a convex solid is the hull
  of its outline's points) hides everything behind it;
* the rim: the top circle's image, a line no tag may cross;
* the outline: the boundary of the whole vessel's image, likewise.

The robot knows where it holds the vessel (the camera's look in the fingers,
:meth:`~executive.execution.episode.Episode.in_hand`) and where it believes the tags are, so it
can predict, for a look pose, whether the vessel will hide a tag (:func:`tags_hidden`) and try
the look poses that keep them clear first; and it drops, from an image, every detection the
vessel cuts (:func:`unhidden`): its corners are not the tag's. Nothing here reads the world.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import cv2
import numpy as np

from executive.perception.fiducials import Detection, project

__all__ = ["Silhouette", "silhouette", "cuts", "unhidden", "tags_hidden", "RIM_POINTS"]

RIM_POINTS = 360  #: points on each circle: 1° apart, ≤ 1 px on the image of a 66 mm rim at 0.15 m
_EDGE_STEP = 1.0  #: px; the outline's edges are sampled this densely


@dataclass(frozen=True, slots=True, eq=False)
class Silhouette:
    """The held vessel's image: what hides a tag behind it (px)."""

    liquid: np.ndarray | None  #: the liquid column's convex hull, (m, 2); None if empty or not in front
    lines: np.ndarray  #: points along the rim and the outline, (k, 2), ≤ 1 px apart: no tag may cross them


def _circle(radius: float, z: float) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * np.pi, RIM_POINTS, endpoint=False)
    return np.c_[radius * np.cos(a), radius * np.sin(a), np.full_like(a, z)]


def _image(K: np.ndarray, X_CW: np.ndarray, P_W: np.ndarray) -> np.ndarray:
    """The points in front of the lens, projected (n, 2); the part in front bounds what is hidden."""
    depth = P_W @ X_CW[2, :3] + X_CW[2, 3]
    return project(K, X_CW, P_W[depth > 1e-3])


def _hull(px: np.ndarray) -> np.ndarray | None:
    return cv2.convexHull(px.astype(np.float32)).reshape(-1, 2).astype(float) if len(px) >= 3 else None


def _edges(poly: np.ndarray) -> np.ndarray:
    """Points along a closed polygon's edges, ≤ :data:`_EDGE_STEP` px apart."""
    out = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / _EDGE_STEP)))
        out.append(a + (b - a) * (np.arange(n)[:, None] / n))
    return np.concatenate(out)


def silhouette(K: np.ndarray, X_WC: np.ndarray, X_WB: np.ndarray, radius: float, height: float,
               fill: float) -> Silhouette | None:
    """The held vessel's image from a camera pose, or None if none of it is in front of the camera.

    Args:
        K: the intrinsic matrix, (3, 3).
        X_WC: the camera's optical frame in the world, (4, 4).
        X_WB: the vessel's bottom centre in the world, its axis along z, (4, 4).
        radius, height: the vessel's (m).
        fill: the liquid's height in it (m).
    """
    X_CW = np.linalg.inv(X_WC)

    def world(P: np.ndarray) -> np.ndarray:
        return P @ X_WB[:3, :3].T + X_WB[:3, 3]

    bottom, rim = _image(K, X_CW, world(_circle(radius, 0.0))), _image(K, X_CW, world(_circle(radius, height)))
    whole = _hull(np.r_[bottom, rim])
    if whole is None:
        return None
    liquid = _hull(np.r_[bottom, _image(K, X_CW, world(_circle(radius, min(fill, height))))]) if fill > 0 else None
    return Silhouette(liquid, np.r_[rim, _edges(whole)])


def _grown(quad: np.ndarray, margin: float) -> np.ndarray:
    """The quad with each corner moved out from its centre by ``margin`` px, as a convex polygon (counter-clockwise)."""
    q = np.asarray(quad, dtype=float)
    c = q.mean(axis=0)
    r = np.linalg.norm(q - c, axis=1)
    g = c + (q - c) * ((r + margin) / np.maximum(r, 1e-9))[:, None]
    return cv2.convexHull(g.astype(np.float32)).reshape(-1, 2).astype(float)


def cuts(s: Silhouette | None, quad: np.ndarray, margin: float) -> bool:
    """Does the vessel's image come within ``margin`` px of a tag's ``quad`` (4, 2) px: its liquid overlaps it,
    or its rim or outline crosses it?"""
    if s is None:
        return False
    g = _grown(quad, margin)
    if s.liquid is not None and len(s.liquid) >= 3:
        area, _ = cv2.intersectConvexConvex(g.astype(np.float32), s.liquid.astype(np.float32))
        if area > 0.0:
            return True
    if len(s.lines) == 0:
        return False
    # a point is inside a convex polygon when it is on the same side of every edge
    e = np.roll(g, -1, axis=0) - g
    rel = s.lines[:, None, :] - g[None, :, :]
    cross = e[None, :, 0] * rel[:, :, 1] - e[None, :, 1] * rel[:, :, 0]
    return bool(np.any(np.all(cross >= 0, axis=1) | np.all(cross <= 0, axis=1)))


def unhidden(detections: Sequence[Detection], s: Silhouette | None, margin: float) -> tuple[Detection, ...]:
    """The detections the vessel's image stays ``margin`` px clear of."""
    return tuple(d for d in detections if not cuts(s, d.corners, margin))


def tags_hidden(K: np.ndarray, X_WC: np.ndarray, s: Silhouette | None, corners_W: Iterable[np.ndarray],
                margin: float, *, size: tuple[int, int]) -> int:
    """How many tags (their believed corners, each (4, 3) in the world) the vessel would cut, or that fall
    outside the image (``size``: width, height px) or behind the camera, seen from ``X_WC``."""
    X_CW = np.linalg.inv(X_WC)
    w, h = size
    hidden = 0
    for P in corners_W:
        P = np.asarray(P, dtype=float)
        if np.any(P @ X_CW[2, :3] + X_CW[2, 3] <= 1e-3):
            hidden += 1
            continue
        q = project(K, X_CW, P)
        if np.any(q < margin) or np.any(q[:, 0] > w - 1 - margin) or np.any(q[:, 1] > h - 1 - margin) \
                or cuts(s, q, margin):
            hidden += 1
    return hidden
