"""Named TCP goal poses of the task, derived from the scene layout (world frame, (4, 4)).

Conventions: the TCP's z axis is the approach direction and its x axis the fingers'
closing axis (:mod:`executive.model`). The nominal approach is horizontal along the
station's +x (``layout.approach_W``):

* the **handle** bar is gripped from above and below (fingers close vertically), so the
  lower finger lifts the sash by form closure, not friction alone; the grip may slide
  along the bar by ``offset`` (m, along ``layout.handle_axis_W``), its orientation is fixed;
* the **vessel** is gripped across its diameter (fingers close horizontally) at
  ``height`` above its bottom (default ``vessel.grasp_height``, so the pads clear a 30 mm
  socket rim). The vessel is axisymmetric, so the grasp may turn by ``yaw`` (rad) about the
  world vertical: the approach direction and the closing axis turn together and the TCP's
  y axis stays vertical (the vessel upright in the fingers, along TCP +y).

Every pose with ``yaw = 0``, ``offset = 0`` and the default height is the nominal one.
Frame names follow Drake's monogram style: ``X_WG`` = gripper (TCP) pose in the world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from executive.motion.ik import pose
from executive.sim.scene import HANDLE_SUPPORT, SASH_GAP, SASH_OVERLAP, SceneLayout, rotz
from executive.task.layout import PAD_HALF_HEIGHT

__all__ = ["GraspGeometry", "pose"]

PRE_HANDLE = 0.10  #: stand-off in front of the handle before the straight approach (m)
VESSEL_LIFT = 0.03  #: lift off the station floor / out of the socket floor before moving (m)
ABOVE_HOLDER = 0.05  #: vessel bottom above the socket floor before lowering (m): clears the 30 mm rim
HOLDER_RETREAT = 0.09  #: pull-back along −approach after release: the 20 mm fingertips clear the 70 mm vessel (m)
CLEAR_OF_SASH = 0.05  #: fingertips this far in front of the sash plane at the pre-vessel pose (m)
FINGERTIP = 0.020  #: fingertips beyond the TCP along the approach (m)
SASH_RAIL = 0.012  #: the sash's bottom rail depth (m), as executive.sim.scene builds it: its front face is the sash's
#: A vessel is lowered to this height above its support, then released (m). The true cylinders rest on the
#: exact surface: lowered to 0 the arm's tracking error (≈ 0.1 mm) pressed the glass with 28 N; released from
#: 2 mm (the old value, set for a 1 mm collision margin) the drop tilted the liquid's surface past 20°; 0.5 mm
#: is a 0.1 m/s touch-down. Lifting, the first 0.5 mm leave the contact with the support.
SET_DOWN = 0.0005


@dataclass(frozen=True, slots=True)
class GraspGeometry:
    """The task's goal poses for one scene."""

    layout: SceneLayout

    @property
    def approach(self) -> np.ndarray:
        return self.layout.approach_W

    @property
    def R_handle(self) -> np.ndarray:
        """TCP orientation at the handle: fingers vertical, approach into the station, (3, 3)."""
        z = self.approach
        x = np.array([0.0, 0.0, 1.0])
        return np.column_stack([x, np.cross(z, x), z])

    @property
    def R_vessel(self) -> np.ndarray:
        """TCP orientation around the vessel: fingers along the station's width, approach inwards, (3, 3)."""
        z = self.approach
        x = self.layout.X_WS[:3, 1]
        return np.column_stack([x, np.cross(z, x), z])

    def R_vessel_at(self, yaw: float) -> np.ndarray:
        """``R_vessel`` turned by ``yaw`` (rad) about the world vertical: TCP y stays up, (3, 3)."""
        return self.R_vessel if yaw == 0.0 else rotz(yaw) @ self.R_vessel

    def _height(self, height: float | None) -> float:
        return self.layout.spec.vessel.grasp_height if height is None else float(height)

    # -------------------------------------------------------------- the station's front
    @property
    def sash_front_W(self) -> np.ndarray:
        """A point of the sash's front face plane (the bottom rail's), (3,); its normal is ``approach``."""
        return self.layout.X_WS[:3, 3] - (SASH_GAP + SASH_RAIL) * self.approach

    @property
    def opening_half_width(self) -> float:
        """Half the clear width of the station's opening, between the posts of the front frame (m)."""
        st = self.layout.spec.station
        post = (st.width - st.sash.width) / 2 + SASH_OVERLAP
        return st.width / 2 - post

    # -------------------------------------------------------------- sash
    @property
    def handle_reach(self) -> float:
        """How far the grip's centre may slide from the bar's centre (m): the bar between its end
        supports, less half a finger (21 mm pads) on either side."""
        return max(0.0, self.layout.spec.station.sash.handle_length / 2 - HANDLE_SUPPORT - PAD_HALF_HEIGHT)

    def handle(self, opening: float, offset: float = 0.0) -> np.ndarray:
        """TCP on the handle bar with the sash raised by ``opening`` (m), ``offset`` (m) along the bar."""
        return pose(self.layout.handle_W(opening) + offset * self.layout.handle_axis_W, self.R_handle)

    def pre_handle(self, opening: float, offset: float = 0.0) -> np.ndarray:
        """Stand-off in front of the handle, on the approach line."""
        X = self.handle(opening, offset)
        X[:3, 3] -= PRE_HANDLE * self.approach
        return X

    # -------------------------------------------------------------- vessel in the station
    def vessel_grasp(self, bottom_W: np.ndarray | None = None, *, yaw: float = 0.0,
                     height: float | None = None) -> np.ndarray:
        """TCP around the vessel standing with its bottom centre at ``bottom_W`` (default: its place)."""
        b = self.layout.vessel_home_W if bottom_W is None else np.asarray(bottom_W, float)
        return pose(b + np.array([0.0, 0.0, self._height(height)]), self.R_vessel_at(yaw))

    def vessel_lifted(self, bottom_W: np.ndarray | None = None, *, yaw: float = 0.0,
                      height: float | None = None) -> np.ndarray:
        X = self.vessel_grasp(bottom_W, yaw=yaw, height=height)
        X[2, 3] += VESSEL_LIFT
        return X

    def pre_vessel(self, lifted: bool = False, *, bottom_W: np.ndarray | None = None, yaw: float = 0.0,
                   height: float | None = None) -> np.ndarray:
        """Outside the sash plane on the vessel's approach line (lifted: at the carrying height).

        The TCP backs out along its own approach axis until the fingertips are
        ``CLEAR_OF_SASH`` in front of the sash's front face; a turned approach crosses the
        plane obliquely, so the way out is longer by 1/cos(yaw).
        """
        X = (self.vessel_lifted if lifted else self.vessel_grasp)(bottom_W, yaw=yaw, height=height)
        depth = float((X[:3, 3] - self.sash_front_W) @ self.approach)
        a = X[:3, 2]
        cos = float(a @ self.approach)
        if yaw == 0.0:
            X[:3, 3] -= (depth + FINGERTIP + CLEAR_OF_SASH) * self.approach
        else:
            X[:3, 3] -= ((depth + CLEAR_OF_SASH) / max(cos, math.cos(math.radians(89.0))) + FINGERTIP) * a
        return X

    # -------------------------------------------------------------- holder
    def holder_grasp(self, *, yaw: float = 0.0, height: float | None = None) -> np.ndarray:
        """TCP around a vessel seated in the holder."""
        return self.vessel_grasp(self.layout.holder_seat_W, yaw=yaw, height=height)

    def above_holder(self, *, yaw: float = 0.0, height: float | None = None) -> np.ndarray:
        """Carrying the vessel with its bottom ``ABOVE_HOLDER`` above the socket floor."""
        X = self.holder_grasp(yaw=yaw, height=height)
        X[2, 3] += ABOVE_HOLDER
        return X

    def holder_retreat(self, *, yaw: float = 0.0, height: float | None = None) -> np.ndarray:
        """Pulled back from a seated, released vessel along −approach."""
        X = self.holder_grasp(yaw=yaw, height=height)
        X[:3, 3] -= HOLDER_RETREAT * X[:3, 2]
        return X
