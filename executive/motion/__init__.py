"""Motion: goal poses, DLS IK, the collision model, RRT* planning, Ruckig timing, the one trajectory type.

Data flows poses → ik → planner (via the collision checker) → smoothing / linear →
:class:`Trajectory`; nothing here imports the world (PyBullet).
"""

from executive.motion.collision import HANDLE_GRIP, VESSEL_HELD, Attached, CollisionChecker
from executive.motion.ik import cartesian_path, pose, solve_ik
from executive.motion.planner import Planner, path_length
from executive.motion.smoothing import excursion, rest_to_rest, smooth
from executive.motion.trajectory import Trajectory

__all__ = ["Attached", "CollisionChecker", "HANDLE_GRIP", "VESSEL_HELD", "cartesian_path", "pose", "solve_ik",
           "Planner", "path_length", "Trajectory", "smooth", "rest_to_rest", "excursion"]
