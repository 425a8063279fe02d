"""Test-side helpers for the physical cell tests: a small DLS IK, a jerk-limited straight
line reference, and a computed-torque tracker.

Deliberately independent of ``executive.motion`` and ``executive.control``: the lab-cell
tests check the *physics* (friction grasp, sash, holder) with the simplest competent
machinery, so a fault there cannot hide a fault here.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from ruckig import InputParameter, Result, Ruckig, Trajectory

from executive.sim.model import ArmModel
from executive.sim.world import World

#: tool orientations (columns: finger axis x, y, approach z) for a horizontal approach along +x
R_VESSEL = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # fingers close along world y
R_HANDLE = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])  # fingers close vertically
NOMINAL = np.array([-0.17, -2.07, 1.9, 0.17, 1.40, 0.0])  # elbow up, wrist forward
HOLDER_SEED = np.array([-1.2, -1.3, 1.2, 0.1, 0.37, 0.0])  # the same posture turned towards the holder


def ik(model: ArmModel, p: np.ndarray, R: np.ndarray, q0: np.ndarray = NOMINAL, iters: int = 300) -> np.ndarray:
    q = np.array(q0, float)
    for _ in range(iters):
        pos, rot = model.fk(q)
        e = np.r_[p - pos, pin.log3(R @ rot.T)]
        if np.linalg.norm(e) < 1e-6:
            return q
        J = model.tcp_jacobian(q)
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), e)
    raise AssertionError(f"test IK did not converge to {p}: residual {np.linalg.norm(e):.2e}")


def line_reference(model: ArmModel, q0: np.ndarray, p1: np.ndarray, *, dt: float, v: float = 0.10,
                   a: float = 0.5, j: float = 5.0, hold: float = 0.3) -> np.ndarray:
    """Joint references (N, 6) for a jerk-limited straight TCP line from FK(q0) to p1 at fixed orientation."""
    p0, R0 = model.fk(q0)
    L = float(np.linalg.norm(p1 - p0))
    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [L]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    traj = Trajectory(1)
    assert Ruckig(1).calculate(inp, traj) == Result.Working
    n = int(np.ceil(traj.duration / dt)) + int(hold / dt)
    qs, q = np.empty((n, 6)), q0.copy()
    for k in range(n):
        s = traj.at_time(min(k * dt, traj.duration))[0][0]
        q = ik(model, p0 + (p1 - p0) * (s / L if L > 0 else 0.0), R0, q, iters=20)
        qs[k] = q
    return qs


def joint_reference(q0: np.ndarray, q1: np.ndarray, *, dt: float, v: float = 0.8, a: float = 2.0,
                    j: float = 10.0, hold: float = 0.3) -> np.ndarray:
    """Jerk-limited, time-synchronised joint move q0 → q1, sampled at dt, (N, 6)."""
    inp = InputParameter(6)
    inp.current_position, inp.target_position = list(q0), list(q1)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v] * 6, [a] * 6, [j] * 6
    traj = Trajectory(6)
    assert Ruckig(6).calculate(inp, traj) == Result.Working
    n = int(np.ceil(traj.duration / dt)) + int(hold / dt)
    return np.array([traj.at_time(min(k * dt, traj.duration))[0] for k in range(n)])


def track(world: World, model: ArmModel, qs: np.ndarray, *, kp: float = 400.0, kd: float = 40.0, on_step=None) -> float:
    """Computed-torque tracking of a sampled joint path; returns the max joint error (rad)."""
    dt = world.dt
    qd_ref = np.gradient(qs, dt, axis=0)
    qdd_ref = np.gradient(qd_ref, dt, axis=0)
    worst = 0.0
    for k in range(len(qs)):
        q, qd = world.arm_state()
        e, ed = q - qs[k], qd - qd_ref[k]
        worst = max(worst, float(np.abs(e).max()))
        tau = model.mass_matrix(q) @ (qdd_ref[k] - kp * e - kd * ed) + model.nonlinear_effects(q, qd)
        world.step(tau)
        if on_step is not None and on_step(k):  # a callback returning True stops the motion
            break
    return worst


def hold(world: World, model: ArmModel, q: np.ndarray, seconds: float, **kw) -> float:
    return track(world, model, np.repeat(q[None, :], int(seconds / world.dt), axis=0), **kw)
