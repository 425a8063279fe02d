"""Motion: IK (DLS), the collision model, RRT* planning and Ruckig smoothing.

Data flows ik → planner (via the collision checker) → smoothing; nothing here imports
the world (PyBullet).
"""

from executive.motion.collision import HANDLE_GRIP, VESSEL_HELD, Attached, CollisionChecker
from executive.motion.config import IKConfig, PlanningConfig, SmoothingConfig
from executive.motion.ik import cartesian_path, pose, solve_ik
from executive.motion.planner import Planner, path_length
from executive.motion.smoothing import Trajectory, smooth

__all__ = ["Attached", "CollisionChecker", "HANDLE_GRIP", "VESSEL_HELD", "IKConfig", "PlanningConfig",
           "SmoothingConfig", "cartesian_path", "pose", "solve_ik", "Planner", "path_length", "Trajectory", "smooth"]
