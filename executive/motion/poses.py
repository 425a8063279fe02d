"""Named TCP goal poses of the task, derived from the scene layout (world frame, (4, 4)).

Conventions: the TCP's z axis is the approach direction and its x axis the fingers'
closing axis (:mod:`executive.model`). Everything is approached horizontally along the
station's +x (``layout.approach_W``):

* the **handle** bar is gripped from above and below (fingers close vertically), so the
  lower finger lifts the sash by form closure, not friction alone;
* the **vessel** is gripped across its diameter (fingers close horizontally) at
  ``vessel.grasp_height`` above its bottom, so the pads clear a 30 mm socket rim.

Frame names follow Drake's monogram style: ``X_WG`` = gripper (TCP) pose in the world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from executive.motion.ik import pose
from executive.sim.scene import SASH_GAP, SceneLayout

__all__ = ["GraspGeometry", "pose"]

PRE_HANDLE = 0.10  #: stand-off in front of the handle before the straight approach (m)
VESSEL_LIFT = 0.03  #: lift off the station floor / out of the socket floor before moving (m)
ABOVE_HOLDER = 0.05  #: vessel bottom above the socket floor before lowering (m): clears the 30 mm rim
HOLDER_RETREAT = 0.09  #: pull-back along −approach after release: the 20 mm fingertips clear the 70 mm vessel (m)
CLEAR_OF_SASH = 0.05  #: fingertips this far in front of the sash plane at the pre-vessel pose (m)
FINGERTIP = 0.020  #: fingertips beyond the TCP along the approach (m)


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

    # -------------------------------------------------------------- sash
    def handle(self, opening: float) -> np.ndarray:
        """TCP on the handle bar with the sash raised by ``opening`` (m)."""
        return pose(self.layout.handle_W(opening), self.R_handle)

    def pre_handle(self, opening: float) -> np.ndarray:
        """Stand-off in front of the handle, on the approach line."""
        return pose(self.layout.handle_W(opening) - PRE_HANDLE * self.approach, self.R_handle)

    # -------------------------------------------------------------- vessel in the station
    def vessel_grasp(self, bottom_W: np.ndarray | None = None) -> np.ndarray:
        """TCP around the vessel standing with its bottom centre at ``bottom_W`` (default: its place)."""
        b = self.layout.vessel_home_W if bottom_W is None else np.asarray(bottom_W, float)
        return pose(b + np.array([0.0, 0.0, self.layout.spec.vessel.grasp_height]), self.R_vessel)

    def vessel_lifted(self, bottom_W: np.ndarray | None = None) -> np.ndarray:
        X = self.vessel_grasp(bottom_W)
        X[2, 3] += VESSEL_LIFT
        return X

    def pre_vessel(self, lifted: bool = False) -> np.ndarray:
        """Outside the sash plane on the vessel's approach line (lifted: at the carrying height)."""
        X = self.vessel_lifted() if lifted else self.vessel_grasp()
        front = self.layout.X_WS[:3, 3] - (SASH_GAP + 0.012) * self.approach  # the sash's front face
        depth = float((X[:3, 3] - front) @ self.approach)
        X[:3, 3] -= (depth + FINGERTIP + CLEAR_OF_SASH) * self.approach
        return X

    # -------------------------------------------------------------- holder
    def holder_grasp(self) -> np.ndarray:
        """TCP around a vessel seated in the holder."""
        return self.vessel_grasp(self.layout.holder_seat_W)

    def above_holder(self) -> np.ndarray:
        """Carrying the vessel with its bottom ``ABOVE_HOLDER`` above the socket floor."""
        X = self.holder_grasp()
        X[2, 3] += ABOVE_HOLDER
        return X

    def holder_retreat(self) -> np.ndarray:
        """Pulled back from a seated, released vessel along −approach."""
        X = self.holder_grasp()
        X[:3, 3] -= HOLDER_RETREAT * self.approach
        return X
