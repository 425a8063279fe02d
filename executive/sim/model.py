"""The controller's model of the arm: Pinocchio, built from the same URDF as the plant.

An immutable ``pin.Model`` and a scratch ``pin.Data`` (Pinocchio's split). The full model
has the six UR5e joints and the Hand-E's two prismatic fingers; :class:`ArmModel` is the
six-joint model the controllers and IK use, with the fingers locked at a given opening
and, optionally, a grasped payload's mass and inertia added to the gripper.

Frames: ``base_link`` (UR's ROS base), ``tool0`` (flange, z out), ``hande_tcp`` (between
the finger pads). Poses returned as (position (3,), rotation (3, 3)) in the frame named by
the caller's convention: world = the robot URDF's root (the Ridgeback's floor frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from executive.robot import BASE_FRAME, FINGER_JOINTS, FINGER_OPEN, FLANGE_FRAME, ROBOT_URDF, TCP_FRAME

__all__ = ["Payload", "ArmModel", "full_model", "finger_lock", "place_root"]


def full_model() -> pin.Model:
    """The 8-DoF model (6 arm joints, 2 fingers) of the robot URDF, fixed base."""
    return pin.buildModelFromUrdf(str(ROBOT_URDF))


def finger_lock(full: pin.Model, finger_opening: float) -> tuple[list[int], np.ndarray]:
    """The finger joints to lock and the configuration that locks them at ``finger_opening`` (m)."""
    q_lock = pin.neutral(full)
    lock = []
    for name in FINGER_JOINTS:
        jid = full.getJointId(name)
        q_lock[full.joints[jid].idx_q] = finger_opening
        lock.append(jid)
    return lock, q_lock


def place_root(model: pin.Model, xyz: tuple[float, float, float], yaw: float) -> pin.SE3:
    """Move a fixed-base model's root to the pose (xyz, yaw about z) in the world, in place."""
    c, s = np.cos(yaw), np.sin(yaw)
    X = pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array(xyz, dtype=float))
    for jid in range(1, model.njoints):
        if model.parents[jid] == 0:
            model.jointPlacements[jid] = X * model.jointPlacements[jid]
    for fid in range(model.nframes):
        if model.frames[fid].parentJoint == 0:
            model.frames[fid].placement = X * model.frames[fid].placement
    return X


@dataclass(frozen=True, slots=True)
class Payload:
    """A rigid payload held by the gripper.

    Attributes:
        mass: kg.
        com_tcp: centre of mass in the TCP frame (m), (3,).
        inertia: rotational inertia about the CoM in TCP axes (kg·m²), (3, 3).
    """

    mass: float
    com_tcp: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]


class ArmModel:
    """Six-joint UR5e + Hand-E dynamics and kinematics from Pinocchio.

    Args:
        finger_opening: where the locked finger joints sit (m per finger).
        payload: a grasped object's inertia added to the last joint (``None``: nothing held).
        base_xyz, base_yaw: where the robot's root stands in the world (m, rad).
    """

    def __init__(self, *, finger_opening: float = FINGER_OPEN, payload: Payload | None = None,
                 base_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0), base_yaw: float = 0.0) -> None:
        full = full_model()
        model = pin.buildReducedModel(full, *finger_lock(full, finger_opening))
        self.tcp_frame = model.getFrameId(TCP_FRAME)
        self.tool0_frame = model.getFrameId(FLANGE_FRAME)
        self.base_frame = model.getFrameId(BASE_FRAME)
        place_root(model, base_xyz, base_yaw)  # the root is fixed to the universe at the base pose
        self.model: pin.Model = model
        self.data: pin.Data = model.createData()
        self._last_joint = model.frames[self.tcp_frame].parentJoint
        self._bare_inertia = pin.Inertia(model.inertias[self._last_joint])
        self.payload: Payload | None = None
        self.set_payload(payload)
        self.nq = model.nq

    def set_payload(self, payload: Payload | None) -> None:
        """Add a held object's inertia to the last link (``None``: the gripper is empty).

        Changes the model in place, so a controller built on this model sees the new belief
        at its next call.
        """
        inertia = pin.Inertia(self._bare_inertia)
        if payload is not None:
            f = self.model.frames[self.tcp_frame]
            inertia += f.placement.act(pin.Inertia(payload.mass, np.array(payload.com_tcp), np.array(payload.inertia)))
        self.model.inertias[self._last_joint] = inertia
        self.payload = payload

    # -------------------------------------------------------------- kinematics
    def fk(self, q: np.ndarray, frame: str = TCP_FRAME) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation (3, 3) of a frame at ``q`` (rad, (6,))."""
        fid = self.model.getFrameId(frame)
        pin.framesForwardKinematics(self.model, self.data, q)
        X = self.data.oMf[fid]
        return X.translation.copy(), X.rotation.copy()

    def tcp_jacobian(self, q: np.ndarray) -> np.ndarray:
        """TCP Jacobian (6, 6), rows (v, ω) in world axes at the TCP origin (LOCAL_WORLD_ALIGNED)."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.tcp_frame, pin.LOCAL_WORLD_ALIGNED)

    def frame_jacobian(self, q: np.ndarray, frame: str, ref: pin.ReferenceFrame = pin.LOCAL_WORLD_ALIGNED) -> np.ndarray:
        """Jacobian (6, 6) of any frame (rows v, ω)."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.model.getFrameId(frame), ref)

    # -------------------------------------------------------------- dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q), (6, 6), symmetric positive definite (kg·m²)."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def nonlinear_effects(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, q̇)·q̇ + G(q), (6,) (N·m)."""
        return pin.nonLinearEffects(self.model, self.data, q, qd).copy()

    def coriolis(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, q̇)·q̇, (6,) (N·m)."""
        return self.nonlinear_effects(q, qd) - self.gravity(q)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q), (6,) (N·m)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ = M(q) q̈ + C(q, q̇) q̇ + G(q), (6,) (N·m)."""
        return pin.rnea(self.model, self.data, q, qd, qdd).copy()
