"""Perception: the wrist camera's images turned into what the robot believes about the cell.

Pure functions of images, intrinsics and the robot's own kinematics (no simulator): the
AprilTags on the fixtures give their planar poses (:mod:`.fiducials`), a depth image gives
where the vessel stands (:mod:`.vessel`), and the held vessel's silhouette says which tags it hides
(:mod:`.occlusion`). :mod:`executive.execution.belief` keeps the result.
"""
