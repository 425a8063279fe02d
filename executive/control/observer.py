"""The generalised-momentum observer: the external joint torques, from the encoders and the commanded torques.

The standard collision detector of torque-controlled arms (De Luca & Mattone, "Sensorless
robot collision detection and hybrid force/motion control", ICRA 2005; Haddadin, De Luca &
Albu-Schäffer, "Robot collisions: a survey on detection, isolation, and identification",
IEEE T-RO 33(6), 2017), and what a UR's protective stop does from its motor currents. With
the generalised momentum p = M(q)·q̇ and Ṁ = C + Cᵀ,

    ṗ = τ + Cᵀ(q, q̇)·q̇ − g(q) + τ_ext,

so the residual

    r(t) = K·( p(t) − p(0) − ∫₀ᵗ (τ + Cᵀq̇ − g + r) ds )

obeys ṙ = K·(τ_ext − r): a first-order estimate of the external torque with bandwidth K, and
no acceleration is ever differentiated. Since Cᵀq̇ − g = Ṁq̇ − (C q̇ + g), the integrand is
τ − n(q, q̇) + Ṁ·q̇ with n the nonlinear effects (one ``pinocchio.nonLinearEffects``) and Ṁ
the backward difference of the mass matrix the momentum needs anyway (one ``crba``). It runs on the robot's own model (what it believes of
its masses and its payload), so the model's errors (heavier links, friction, an unknown
payload) appear in r as a slowly varying external torque; :class:`CollisionDetector` looks
for what changes faster than that.

It is stepped at 500 Hz, the rate of a UR's safety loop (every second 1 kHz cycle, with the
mean commanded torque of both).
"""

from __future__ import annotations

import math
import operator

import numpy as np
import pinocchio as pin

from executive.sim.model import ArmModel

__all__ = ["MomentumObserver", "CollisionDetector", "thresholds"]

GAIN = 50.0  #: 1/s; the residual's bandwidth: 63 % of a step of external torque within 20 ms, and the encoders'
#: velocity noise (5e-4 rad/s through M ≈ 3.5 kg·m² on the shoulder) at K·M·σ ≈ 0.09 N·m
RATE_DIVIDER = 2  #: 1 kHz cycles per observer step (500 Hz)
_LOWER = np.tril_indices(6, -1)  #: the mass matrix's strict lower triangle


def _symmetric(M: np.ndarray) -> np.ndarray:
    """``M`` (a new array) with its lower triangle copied from its upper one, in place: CRBA computes the upper
    triangle only, and some Pinocchio releases return it unmirrored. About a tenth of the cost of ``np.triu`` twice."""
    M[_LOWER] = M.T[_LOWER]
    return M


class MomentumObserver:
    """r ≈ τ_ext (N·m, (6,)) from the measured joints and the torques applied (module docstring).

    Args:
        model: the robot's own arm model (its payload belief included); used only for M, C, g.
        dt: the control period (s); gain: K (1/s); divider: control cycles per observer step.
    """

    def __init__(self, model: ArmModel, dt: float, *, gain: float = GAIN, divider: int = RATE_DIVIDER) -> None:
        self.model = model
        self._m, self._d = model.model, model.model.createData()
        self.gain = gain
        self.divider = max(1, int(divider))
        self.h = dt * self.divider  #: the observer's own step (s)
        self.residual = np.zeros(6)  #: r (N·m)
        self.M = np.eye(6)  #: the mass matrix at the last step (kg·m²)
        self.nle = np.zeros(6)  #: C(q, q̇)·q̇ + g(q) at the last step (N·m)
        self._p0 = np.zeros(6)
        self._integral = np.zeros(6)
        self._tau = np.zeros(6)
        self._k = 0
        self.steps = 0  #: observer steps since the last reset

    def _momentum(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        self.M = M = _symmetric(pin.crba(self._m, self._d, q).copy())
        return M @ qd

    def reset(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Start from (q, q̇) with r = 0."""
        self._p0 = self._momentum(q, qd)
        self._integral[:] = 0.0
        self.residual[:] = 0.0
        self._tau[:] = 0.0
        self._k = 0
        self.steps = 0

    def update(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> bool:
        """Add one control cycle: the measured q, q̇ now and the torque the drives applied over the cycle that
        led here; True when r was stepped."""
        self._tau += tau
        self._k += 1
        if self._k < self.divider:
            return False
        tau_mean = self._tau / self._k
        self._tau[:] = 0.0
        self._k = 0
        M_prev = self.M
        p = self._momentum(q, qd)  # also sets self.M
        n = self.nle = pin.nonLinearEffects(self._m, self._d, q, qd)
        Md_qd = (self.M - M_prev) @ qd / self.h if self.steps else 0.0
        self._integral += (tau_mean - n + Md_qd + self.residual) * self.h
        self.residual = self.gain * (p - self._p0 - self._integral)
        self.steps += 1
        return True


class CollisionDetector:
    """A protective stop on the observer: a change of r faster than the model's errors change.

    The model's errors (a 5 % mass error, an unknown payload) make r drift with the configuration
    over a motion, at the motion's own pace; a contact changes it within the observer's
    bandwidth. So r is compared with a slow baseline, its own low-pass with time constant
    ``baseline_s``, and a joint whose difference passes its threshold trips. The one fast change
    of the model error is the joints' Coulomb friction flipping as a joint reverses (2·τ_c in a
    few milliseconds), so a threshold is that flip at the friction's largest plausible value plus
    an allowance for the drift the baseline lags (:func:`thresholds`). The model's mass error also
    shows as a fraction of the inertial torque M·q̈, which the reference's acceleration changes as
    fast as the motion starts and stops: each threshold grows by ``inertia_error`` of |M·q̈_ref|
    (a dynamic threshold, Haddadin et al. 2017 §IV), the mass matrix the observer's own — and by
    the same fraction of the change of the gravity (and Coriolis) torque the baseline has not
    caught up with yet (its difference from its own low-pass, the baseline's time constant):
    the residual of a mass error drifts with that change.

    Args:
        observer: the momentum observer. thresholds: per joint (N·m). warmup_s: no trip until the
        residual has settled (5 time constants). baseline_s: the baseline's time constant (s).
        inertia_error: the relative error of the model's inertia allowed for (links +5 % ± 5 %, a payload's).
    """

    def __init__(self, observer: MomentumObserver, thresholds: np.ndarray, *, warmup_s: float = 0.05,
                 baseline_s: float = 0.5, inertia_error: float = 0.2) -> None:
        self.observer = observer
        self.warmup = max(1, int(round(warmup_s / observer.h)))
        self._a = 1.0 - math.exp(-observer.h / baseline_s)
        self.thresholds = np.array(thresholds, dtype=float)
        self.thresholds.setflags(write=False)  # read-only: the static check below keeps a copy as floats
        if not inertia_error >= 0.0:
            raise ValueError(f"inertia_error must be >= 0, got {inertia_error}")
        self.inertia_error = float(inertia_error)
        self._static = self.thresholds.tolist()
        #: the thresholds, dynamic part included (N·m), at the last step whose difference passed the static ones
        #: (only such a step can trip, and only a trip reads them)
        self.limit = self.thresholds.copy()
        self._n_lp = np.zeros(6)
        self.baseline = np.zeros(6)
        self.difference = np.zeros(6)  #: r − baseline at the last step (N·m)

    def reset(self, q: np.ndarray, qd: np.ndarray) -> None:
        self.observer.reset(q, qd)
        self.baseline[:] = 0.0
        self.difference[:] = 0.0

    def update(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, qdd_ref: np.ndarray) -> int | None:
        """Add one control cycle (q̈_ref: the reference's acceleration, rad/s²); the joint (0–5) whose residual
        changed past its threshold, or None."""
        ob = self.observer
        if not ob.update(q, qd, tau):
            return None
        r = ob.residual
        if ob.steps <= self.warmup:
            self.baseline[:] = r  # settling: the baseline follows r until the observer has converged
            self._n_lp[:] = ob.nle
            return None
        np.subtract(r, self.baseline, self.difference)
        self.baseline += self._a * self.difference
        self._n_lp += self._a * (ob.nle - self._n_lp)
        if all(map(operator.le, map(abs, self.difference.tolist()), self._static)):
            return None  # within the static thresholds, so within the dynamic ones, which only add to them
        self.limit = self.thresholds + self.inertia_error * (np.abs(ob.M @ qdd_ref) + np.abs(ob.nle - self._n_lp))
        over = np.abs(self.difference) / self.limit
        j = int(np.argmax(over))
        return j if over[j] > 1.0 else None


    def hold(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> None:
        """Add one control cycle with the baseline frozen (no trip): after a stop, the difference converges to the
        torque the contact goes on exerting, which the stop's first milliseconds show only in part."""
        ob = self.observer
        if ob.update(q, qd, tau) and ob.steps > self.warmup:
            np.subtract(ob.residual, self.baseline, self.difference)


def thresholds(coulomb: np.ndarray, *, friction_scale: float = 1.5,
               drift: tuple[float, ...] = (0.5, 0.5, 0.5, 0.2, 0.2, 0.1)) -> np.ndarray:
    """A detector's thresholds (N·m, (6,)): the Coulomb flip ``2·friction_scale·τ_c`` of the robot's identified
    friction ``coulomb`` (N·m, (6,)) at its largest plausible scale, plus the baseline's lag ``drift``.

    At the UR5e's nominal friction (0.5, 0.5, 0.3, 0.05, 0.05, 0.005 N·m) this is 2.0, 2.0, 1.4, 0.35, 0.35,
    0.115 N·m: a 10 N push at a 0.5 m lever is 5 N·m on the large joints.
    """
    return 2.0 * friction_scale * np.asarray(coulomb, dtype=float) + np.asarray(drift)
