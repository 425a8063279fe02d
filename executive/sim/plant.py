"""The plant mismatch: how the simulated robot differs from the controller's model.

:class:`Plant` wraps a :class:`~executive.sim.world.World` (which it never bypasses) and adds,
per :class:`~executive.task.control.PlantSpec`:

* **payload** — a point mass ``payload_mass`` at ``payload_com_tcp`` (TCP frame) that the
  PyBullet arm carries as the force it would exert on the gripper: weight plus d'Alembert
  force, ``F = m·(g − a_com)``, applied at the CoM every step. ``a_com`` is the second
  backward difference of the CoM's world position (one step late, fine for a 0.36 kg mass
  on a ~30 kg arm). The payload's own rotational inertia (≈ 2·10⁻⁴ kg·m² for the beaker)
  is neglected. The controller's model holds ``model_payload_mass`` instead
  (:meth:`Plant.model_payload`): 0 means it does not know the vessel is there;
* **link masses** — :meth:`World.scale_link_masses` (plant only);
* **joint friction** — :meth:`World.set_joint_friction` (viscous + Coulomb, plant only);
* **encoder noise** — Gaussian, std ``encoder_noise`` (rad) on q and ``velocity_noise``
  (rad/s) on q̇, drawn from the one seeded ``numpy.random.Generator`` passed in;
* **control delay** — a command reaches the joints ``delay_cycles`` steps after it was
  computed (until then the first command is held);
* **force pulses** — world-frame forces at the TCP over given time windows.
"""

from __future__ import annotations

import numpy as np

from executive.robot import TCP_FRAME
from executive.sim.model import Payload
from executive.sim.world import World
from executive.task.control import PlantSpec

__all__ = ["Plant"]

_TCP = TCP_FRAME
_NOISE_BLOCK = 1024  #: cycles of encoder noise drawn at a time (one generator call per second of control)


class Plant:
    """A World seen through the plant mismatch.

    Args:
        spec: the mismatch.
        world: the simulated cell; link masses and friction are changed on it here, once.
        rng: the source of encoder noise (keyword only, from the run's one seed).
    """

    def __init__(self, spec: PlantSpec, world: World, *, rng: np.random.Generator) -> None:
        self.spec = spec
        self.world = world
        self.rng = rng
        if spec.link_mass_scale != 1.0:
            world.scale_link_masses(spec.link_mass_scale)
        if any(spec.viscous) or any(spec.coulomb):
            world.set_joint_friction(np.array(spec.viscous), np.array(spec.coulomb))
        if world.base is not None:  # a driving base: what its wheel odometry gets wrong
            world.base.scale_error, world.base.yaw_error = spec.odometry_scale_error, spec.odometry_yaw_error
        self.dt = world.dt
        self._d = spec.delay_cycles
        self._buf: list[np.ndarray] = []  # the commands in flight, a ring of delay_cycles entries
        self._i = 0
        self._m = spec.payload_mass
        self._com = np.array(spec.payload_com_tcp)
        self._g = np.array([0.0, 0.0, -world.sim.gravity])
        self._hist: list[np.ndarray] = []
        self._pulses = tuple((p.t, p.t + p.duration, np.array(p.force)) for p in spec.pulses)
        self._qn, self._vn = spec.encoder_noise, spec.velocity_noise
        self._noisy = self._qn > 0.0 or self._vn > 0.0
        self._nq = self._nv = np.empty((0, 6))  # pre-drawn noise, one row per cycle
        self._k = 0

    def _draw(self) -> None:
        """The next block of encoder noise: rows k = cycles, 12 standard normals each (q then q̇), as
        one draw of 12 per cycle would give them, scaled."""
        n = self.rng.standard_normal((_NOISE_BLOCK, 12))
        self._nq, self._nv = self._qn * n[:, :6], self._vn * n[:, 6:]
        self._k = 0

    def push(self, t0: float, duration: float, force: np.ndarray) -> None:
        """Add a push at the TCP from ``t0`` for ``duration`` s (world force, N, (3,)): one drawn as its step begins."""
        self._pulses = (*self._pulses, (float(t0), float(t0) + float(duration), np.array(force, dtype=float)))

    def model_payload(self) -> Payload | None:
        """The payload the controller's model should hold (``None``: it believes the gripper is empty)."""
        if self.spec.model_payload_mass <= 0.0:
            return None
        return Payload(self.spec.model_payload_mass, self.spec.payload_com_tcp, ((0.0,) * 3,) * 3)

    def true_payload(self) -> Payload | None:
        """The payload the plant really carries (as a point mass)."""
        if self._m <= 0.0:
            return None
        return Payload(self._m, self.spec.payload_com_tcp, ((0.0,) * 3,) * 3)

    def measure(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the encoders report for the true state ``(q, q̇)``: plus noise (new arrays)."""
        if not self._noisy:
            return q, qd
        k = self._k
        if k == len(self._nq):
            self._draw()
            k = 0
        self._k = k + 1
        return q + self._nq[k], qd + self._nv[k]

    def actuate(self, tau: np.ndarray) -> None:
        """Send a torque command (N·m, (6,)); it reaches the joints after the delay; step the world."""
        w = self.world
        if self._d:
            buf = self._buf
            if not buf:
                buf += [tau] * self._d  # until the first command arrives, it is held
            i = self._i
            applied, buf[i] = buf[i], tau
            self._i = (i + 1) % self._d
        else:
            applied = tau
        if self._pulses:
            t = w.time
            for t0, t1, f in self._pulses:
                if t0 <= t < t1:
                    w.apply_external_force("robot", _TCP, f)
        if self._m > 0.0:
            p, R = w.tcp_pose()
            c = p + R @ self._com
            h = self._hist
            h.append(c)
            if len(h) > 3:
                del h[0]
            acc = (h[-1] - 2.0 * h[-2] + h[-3]) / (self.dt * self.dt) if len(h) == 3 else 0.0
            w.apply_external_force("robot", _TCP, self._m * (self._g - acc), c)
        w.step(applied)
