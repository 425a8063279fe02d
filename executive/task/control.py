"""The task file's ``controller`` and ``plant`` sections, as strict frozen specs.

``controller`` names a registered law and overrides some of its gains; each gain is a
scalar (every joint) or six values (θ1…θ6)::

    controller:
      name: mbsmc
      gains: {P1: 100.0, P2: 1.0, P3: 60.0}

``plant`` says how the simulated robot differs from the controller's model (see
:mod:`executive.sim.plant`). Every knob can be zero; :meth:`PlantSpec.ideal` zeroes them all.

The default mismatch, and why it is "moderate":

* payload: the 0.36 kg vessel (0.12 kg glass + 0.24 kg electrolyte, the scene's default)
  held at the TCP, which the controller's model does not know (``model_payload_mass`` 0).
  In a task the vessel is physically in the fingers; the tuner and the controller benchmark
  emulate it with ``payload_mass`` (:func:`executive.control.tune.tuning_plant` sets it to
  the scene's vessel mass);
* link masses and inertias 5 % heavier than the URDF (a typical CAD-vs-real spread);
* joint friction (viscous b, Coulomb τ_c) scaled with each joint's inertia so every joint
  sees a friction acceleration of the same order (≈ 1 rad/s²): b = (0.5, 0.5, 0.3, 0.05,
  0.05, 0.005) N·m·s/rad and τ_c = (0.5, 0.5, 0.3, 0.05, 0.05, 0.005) N·m. The URDF has no
  rotor inertia, so wrist 3 carries only ≈ 1.1·10⁻³ kg·m²; a harmonic-drive friction of
  ~1 N·m on it would be a 900 rad/s² disturbance no law here is meant to reject;
* encoder noise 1·10⁻⁵ rad (≈ a 19-bit absolute encoder) and velocity noise 5·10⁻⁴ rad/s;
* a control delay of one cycle (1 ms at 1 kHz: the command reaches the joints one step late);
* one 3 N horizontal push at the TCP for 0.1 s at t = 5 s (someone brushing the arm).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Annotated, Any, Literal, Self, Union

from pydantic import Discriminator, Field, Tag, model_validator

from executive.task.types import Frozen, NonNegFloat, PosFloat, Vec3, Vec6

__all__ = ["Gain", "SMCGains", "NMBSMCGains", "PIDGains", "GAINS", "CONTROLLER_NAMES", "MBSMCSpec", "NMBSMCSpec",
           "PIDSpec", "ControllerSpec", "controller_spec", "ForcePulseSpec", "PlantSpec"]

Six = Vec6
#: a gain: one value for every joint, or one per joint (θ1…θ6)
Gain = float | Six
NonNegSix = tuple[NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat]


def _values(g: Gain) -> tuple[float, ...]:
    return (g,) if isinstance(g, (int, float)) else tuple(g)


class SMCGains(Frozen):
    """Sliding-surface gains σ = P1·e + P2·ė and switching gain P3: the paper's PSO result, 100/1/60.

    Our own PSO of MBSMC (same procedure as :class:`PIDGains`) found P1 126, P2 0.645, P3 159
    (P1/P2 = 195 against the paper's 100); the defaults stay the paper's, which already meet
    every threshold on the default task.
    """

    P1: Gain = 100.0  #: position weight of the surface (1/s when P2 = 1)
    P2: Gain = 1.0  #: velocity weight of the surface (dimensionless here)
    P3: Gain = 60.0  #: switching gain (rad/s² after division by P2, via M for MBSMC; N·m for NMBSMC)

    @model_validator(mode="after")
    def _positive(self) -> Self:
        for k in ("P1", "P2", "P3"):
            if min(_values(getattr(self, k))) <= 0:
                raise ValueError(f"{k}: must be > 0, got {getattr(self, k)}")
        return self


class NMBSMCGains(SMCGains):
    """NMBSMC's gains. Without a model its terms are torques (N·m/rad, N·m), so the paper's
    100/1/60 — tuned for the model-based law, where they act through M(q) — are not
    transferable: at 1 kHz they make wrist 3 (≈ 1.1·10⁻³ kg·m²) unstable. Defaults: the
    same PSO as the other laws (see :class:`PIDGains`), two joint groups θ1–θ3 / θ4–θ6.
    Reproduce: ``python -m executive.control.tune --controller nmbsmc --particles 10 --iterations 10``.
    """

    P1: Gain = (9.481, 9.481, 9.481, 12.93, 12.93, 12.93)
    P2: Gain = (0.02863, 0.02863, 0.02863, 0.03414, 0.03414, 0.03414)
    P3: Gain = (1000.0, 1000.0, 1000.0, 20.19, 20.19, 20.19)


class PIDGains(Frozen):
    """Per-joint PID gains (N·m/rad, N·m/(rad·s), N·m·s/rad), no gravity term.

    The paper gives no PID gains. Defaults: the result of the same PSO that tunes the SMC
    laws (:mod:`executive.control.tune`: same cost — max-joint RMSE + 1e-3·effort + 0.1·chattering —,
    same 3 s reference, default plant mismatch, task seed 7, 10 particles × 10 iterations,
    log-space bounds, two joint groups θ1–θ3 / θ4–θ6), cost 6.6·10⁻³ (NMBSMC's best 9.0·10⁻³,
    MBSMC's 9.5·10⁻⁴). Reproduce: ``python -m executive.control.tune --controller pid --particles 10
    --iterations 10``.
    """

    kp: Gain = (3790.0, 3790.0, 3790.0, 155.6, 155.6, 155.6)
    ki: Gain = (381.1, 381.1, 381.1, 206.6, 206.6, 206.6)
    kd: Gain = (118.7, 118.7, 118.7, 0.4962, 0.4962, 0.4962)
    derivative_cutoff: PosFloat = 200.0  #: first-order filter on the measured velocity (Hz)

    @model_validator(mode="after")
    def _non_negative(self) -> Self:
        for k in ("kp", "ki", "kd"):
            if min(_values(getattr(self, k))) < 0:
                raise ValueError(f"{k}: must be ≥ 0, got {getattr(self, k)}")
        return self


#: The gains model of every registered law, by the name task files and the CLI use.
GAINS: Mapping[str, type[Frozen]] = MappingProxyType({"mbsmc": SMCGains, "nmbsmc": NMBSMCGains, "pid": PIDGains})
#: The controllers a task can name, in the paper's order.
CONTROLLER_NAMES: tuple[str, ...] = tuple(GAINS)


class MBSMCSpec(Frozen):
    """``controller: {name: mbsmc, gains: {...}}``: the model-based SMC and its gains (missing ones default)."""

    name: Literal["mbsmc"] = "mbsmc"
    gains: SMCGains = SMCGains()


class NMBSMCSpec(Frozen):
    """``controller: {name: nmbsmc, gains: {...}}``."""

    name: Literal["nmbsmc"]
    gains: NMBSMCGains = NMBSMCGains()


class PIDSpec(Frozen):
    """``controller: {name: pid, gains: {...}}``."""

    name: Literal["pid"]
    gains: PIDGains = PIDGains()


def _controller_tag(v: Any) -> str:
    """The law a ``controller`` section names; a section without ``name`` is the default MBSMC."""
    name = v.get("name", "mbsmc") if isinstance(v, dict) else getattr(v, "name", "mbsmc")
    return name if name in GAINS else "unknown"


#: The ``controller`` section: which registered law runs, and its gains (each law's own model,
#: so an unknown gain or a bad value is rejected with its key path, ``controller.gains.P4``).
ControllerSpec = Annotated[
    Union[Annotated[MBSMCSpec, Tag("mbsmc")], Annotated[NMBSMCSpec, Tag("nmbsmc")], Annotated[PIDSpec, Tag("pid")]],
    Discriminator(_controller_tag, custom_error_type="controller_name",
                  custom_error_message=f"name: must be one of {', '.join(GAINS)}"),
]

_SPECS: Mapping[str, type[Frozen]] = MappingProxyType({"mbsmc": MBSMCSpec, "nmbsmc": NMBSMCSpec, "pid": PIDSpec})


def controller_spec(name: str, gains: Frozen | None = None) -> MBSMCSpec | NMBSMCSpec | PIDSpec:
    """The ``controller`` section for law ``name``, with ``gains`` or the law's defaults.

    Raises:
        KeyError: ``name`` is not a registered law.
    """
    cls = _SPECS[name]
    return cls(name=name) if gains is None else cls(name=name, gains=gains)  # type: ignore[return-value]


class ForcePulseSpec(Frozen):
    """A force applied at the TCP (world frame) from ``t`` for ``duration`` seconds."""

    t: NonNegFloat  #: s after the tracking loop starts
    duration: PosFloat  #: s
    force: Vec3  #: N, world frame


class PlantSpec(Frozen):
    """How the simulated robot differs from the controller's model. Defaults: moderate (module docstring)."""

    #: an emulated payload (kg) for runs with nothing physical in the hand (tuning, bench/controllers.py):
    #: the plant applies its weight and inertial force at the TCP. The executive carries the real
    #: vessel in PyBullet and requires 0 here.
    payload_mass: NonNegFloat = 0.0
    payload_com_tcp: Vec3 = (0.0, 0.0, 0.0)  #: its centre of mass in the TCP frame (m)
    model_payload_mass: NonNegFloat = 0.0  #: what the controller's model believes it holds (kg)
    link_mass_scale: PosFloat = 1.05  #: plant link masses and inertias ÷ the URDF's
    viscous: NonNegSix = (0.5, 0.5, 0.3, 0.05, 0.05, 0.005)  #: N·m·s/rad
    coulomb: NonNegSix = (0.5, 0.5, 0.3, 0.05, 0.05, 0.005)  #: N·m
    encoder_noise: NonNegFloat = 1e-5  #: std of the measured joint angle (rad)
    velocity_noise: NonNegFloat = 5e-4  #: std of the measured joint velocity (rad/s)
    delay_cycles: Annotated[int, Field(ge=0, le=50)] = 1  #: whole control cycles between command and joint
    pulses: tuple[ForcePulseSpec, ...] = (ForcePulseSpec(t=5.0, duration=0.1, force=(3.0, 0.0, 0.0)),)

    @classmethod
    def ideal(cls) -> "PlantSpec":
        """The plant the model describes exactly: every knob zero."""
        return cls(payload_mass=0.0, link_mass_scale=1.0, viscous=(0.0,) * 6, coulomb=(0.0,) * 6,
                   encoder_noise=0.0, velocity_noise=0.0, delay_cycles=0, pulses=())
