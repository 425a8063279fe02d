"""Pinocchio's model against PyBullet's own dynamics of the same URDF, and gravity holding."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from executive.sim.model import ArmModel, full_model
from executive.sim.world import World

from conftest import sim_spec


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))


def test_mass_matrix_and_inverse_dynamics_match_pybullet_with_the_gripper(layout):
    """Same URDF, same inertias (URDF_USE_INERTIA_FROM_FILE, explicit zero frame inertias): the two engines agree."""
    model = full_model()
    data = model.createData()
    rng = np.random.default_rng(3)
    with World(layout, sim_spec()) as world:
        for _ in range(25):
            q = np.r_[rng.uniform(-np.pi, np.pi, 6), rng.uniform(0.0, 0.025, 2)]
            qd, qdd = rng.normal(0, 1.0, 8), rng.normal(0, 3.0, 8)
            M = pin.crba(model, data, q)
            M = np.triu(M) + np.triu(M, 1).T
            assert _rel(world.reference_mass_matrix(q), M) <= 1e-6
            tau = pin.rnea(model, data, q, qd, qdd)
            assert _rel(world.reference_inverse_dynamics(q, qd, qdd), tau) <= 1e-6


def test_wrist_inertias_are_the_files_not_recomputed_from_collision_shapes(layout):
    """Without URDF_USE_INERTIA_FROM_FILE PyBullet would shrink the wrist inertias 40-80x; the diagonal must match the file."""
    model = full_model()
    with World(layout, sim_spec()) as world:
        q = np.r_[0.2, -1.0, 1.0, 0.3, 0.5, 0.1, 0.01, 0.01]
        M_ref = world.reference_mass_matrix(q)
    M = pin.crba(model, model.createData(), q)
    assert abs(M_ref[5, 5] - M[5, 5]) / M[5, 5] < 1e-6
    assert M[5, 5] > 2.0e-4  # wrist_3 izz 2.58e-4 plus the gripper about its axis


def test_gravity_compensation_alone_holds_the_arm(layout):
    """τ = G(q) from Pinocchio cancels PyBullet's gravity exactly when both models are the same: drift ≤ 1e-4 rad in 2 s."""
    model = ArmModel()
    with World(layout, sim_spec()) as world:
        q0, _ = world.arm_state()
        for _ in range(int(2.0 / world.dt)):
            q, _ = world.arm_state()
            world.step(model.gravity(q))
        q, qd = world.arm_state()
    assert np.abs(q - q0).max() <= 1e-4
    assert np.abs(qd).max() <= 1e-3


def test_without_gravity_compensation_the_arm_falls(layout):
    """Zero torque: the UR5e cannot hold itself (no brakes in torque mode), so the same check must fail."""
    with World(layout, sim_spec()) as world:
        q0, _ = world.arm_state()
        for _ in range(200):
            world.step(np.zeros(6))
        q, _ = world.arm_state()
    assert np.abs(q - q0).max() > 1e-2


def test_torque_commands_are_saturated_at_the_ur5e_limits(layout):
    """A 1000 N·m request is clipped to 150 N·m (shoulder) and 28 N·m (wrist), and the saturation is flagged."""
    with World(layout, sim_spec()) as world:
        world.step(np.array([1000.0, 0, 0, -1000.0, 0, 0]))
        np.testing.assert_allclose(world.last_tau, [150.0, 0, 0, -28.0, 0, 0])
        assert world.saturated.tolist() == [True, False, False, True, False, False]
