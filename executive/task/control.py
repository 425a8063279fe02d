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
from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Field, Tag

from executive.task.scene import SimSpec
from executive.task.types import Frozen, span

__all__ = ["GAIN_MAX", "DT_MIN", "Gain", "PosGain", "NonNegGain", "SMCGains", "NMBSMCGains", "PIDGains", "CTCGains",
           "PIDGGains", "GAINS", "CONTROLLER_NAMES", "MBSMCSpec", "NMBSMCSpec", "PIDSpec", "CTCSpec", "PIDGSpec",
           "ControllerSpec", "controller_spec", "ForcePulseSpec", "PlantSpec"]

#: The largest torque-law gain a task may set: 1e6 (the paper's are ≤ 1e3, the PSO's ≤ 4e3); beyond it a 1e-5 rad
#: encoder noise alone commands more than the 150 N·m the joints have, so nothing is controlled any more.
#: (CTC's gains are accelerations per unit error, through M(q): their bounds come from sampling, :class:`CTCGains`.)
GAIN_MAX = 1e6
#: The shortest control period a task can set (s): ``sim.time_step``'s lower bound (10 kHz).
DT_MIN: float = next(float(m.ge) for m in SimSpec.model_fields["time_step"].metadata if getattr(m, "ge", None))
_Pos = Annotated[float, Field(gt=0, le=GAIN_MAX)]
_NonNeg = Annotated[float, Field(ge=0, le=GAIN_MAX)]
#: a gain: one value for every joint, or one per joint (θ1…θ6); each ≤ GAIN_MAX
Gain = float | tuple[float, float, float, float, float, float]
PosGain = _Pos | tuple[_Pos, _Pos, _Pos, _Pos, _Pos, _Pos]  #: an SMC gain: each > 0
NonNegGain = _NonNeg | tuple[_NonNeg, _NonNeg, _NonNeg, _NonNeg, _NonNeg, _NonNeg]  #: a PID gain: each ≥ 0


def _gain(what: str, unit: str, positive: bool, bound: str | None = None) -> Any:
    sign = "> 0" if positive else "≥ 0"
    bound = bound or f"≤ {GAIN_MAX:g}: beyond it encoder noise alone saturates the joints"
    return Field(description=f"{what}{f' ({unit})' if unit else ''}: one value for every joint or six (θ1…θ6); each {sign} and "
                             f"{bound}", json_schema_extra={"unit": unit})


def _six(lo: float, hi: float, unit: str, what: str, why: str) -> Any:
    item = Annotated[float, Field(ge=lo, le=hi)]
    return Annotated[tuple[item, item, item, item, item, item],
                     Field(description=f"{what} (θ1…θ6, {unit}); each {lo:g}–{hi:g} {unit}: {why}",
                           json_schema_extra={"unit": unit})]


class SMCGains(Frozen):
    """Sliding-surface gains σ = P1·e + P2·ė and switching gain P3: the paper's PSO result, 100/1/60.

    Our own PSO of MBSMC (same procedure as :class:`PIDGains`) found P1 126, P2 0.645, P3 159
    (P1/P2 = 195 against the paper's 100); the defaults stay the paper's, which already meet
    every threshold on the default task.
    """

    P1: Annotated[PosGain, _gain("position weight of the surface (with P2 = 1)", "1/s", True)] = 100.0
    P2: Annotated[PosGain, _gain("velocity weight of the surface", "", True)] = 1.0
    P3: Annotated[PosGain, _gain("switching gain (after division by P2, through M(q))", "rad/s²", True)] = 60.0


class NMBSMCGains(SMCGains):
    """NMBSMC's gains. Without a model its terms are torques (N·m/rad, N·m), so the paper's
    100/1/60 — tuned for the model-based law, where they act through M(q) — are not
    transferable: at 1 kHz they make wrist 3 (≈ 1.1·10⁻³ kg·m²) unstable. Defaults: the
    same PSO as the other laws (see :class:`PIDGains`), two joint groups θ1–θ3 / θ4–θ6.
    Reproduce: ``python -m executive.control.tune --controller nmbsmc --particles 10 --iterations 10``.
    """

    P1: Annotated[PosGain, _gain("position weight of the surface", "N·m/rad", True)] = (
        9.481, 9.481, 9.481, 12.93, 12.93, 12.93)
    P2: Annotated[PosGain, _gain("velocity weight of the surface", "N·m·s/rad", True)] = (
        0.02863, 0.02863, 0.02863, 0.03414, 0.03414, 0.03414)
    P3: Annotated[PosGain, _gain("switching gain", "N·m", True)] = (1000.0, 1000.0, 1000.0, 20.19, 20.19, 20.19)


class PIDGains(Frozen):
    """Per-joint PID gains (N·m/rad, N·m/(rad·s), N·m·s/rad), no gravity term.

    The paper gives no PID gains. Defaults: the result of the same PSO that tunes the SMC
    laws (:mod:`executive.control.tune`: same cost — max-joint RMSE + 1e-3·effort + 0.1·chattering —,
    same 3 s reference, default plant mismatch, task seed 7, 10 particles × 10 iterations,
    log-space bounds, two joint groups θ1–θ3 / θ4–θ6), cost 6.6·10⁻³ (NMBSMC's best 9.0·10⁻³,
    MBSMC's 9.5·10⁻⁴). Reproduce: ``python -m executive.control.tune --controller pid --particles 10
    --iterations 10``.
    """

    kp: Annotated[NonNegGain, _gain("proportional gain", "N·m/rad", False)] = (3790.0, 3790.0, 3790.0, 155.6, 155.6, 155.6)
    ki: Annotated[NonNegGain, _gain("integral gain", "N·m/(rad·s)", False)] = (381.1, 381.1, 381.1, 206.6, 206.6, 206.6)
    kd: Annotated[NonNegGain, _gain("derivative gain", "N·m·s/rad", False)] = (118.7, 118.7, 118.7, 0.4962, 0.4962, 0.4962)
    derivative_cutoff: Annotated[float, span(0, 5000, "Hz", "first-order filter on the measured velocity",
                                             "below the Nyquist frequency of the fastest (10 kHz) control rate",
                                             lo_open=True)] = 200.0


_PAPER = SMCGains()
#: Jury's test on the sampled double integrator that computed torque leaves (semi-implicit Euler,
#: a = −Kp·e − Kd·ė): stable iff Kd·dt < 2 and Kp·dt² + 2·Kd·dt < 4. At the fastest rate a task
#: can set (dt = DT_MIN) these are the largest gains any rate could run.
_CTC_KD_MAX = float(round(2.0 / DT_MIN))
_CTC_KP_MAX = float(round(4.0 / DT_MIN**2))
_CTCKp = Annotated[float, Field(gt=0, lt=_CTC_KP_MAX)]
_CTCKd = Annotated[float, Field(gt=0, lt=_CTC_KD_MAX)]


class CTCGains(Frozen):
    """Computed-torque PD gains (1/s², 1/s): U = M(q)(q̈_d − Kd·ė − Kp·e) + C q̇ + G, through MBSMC's model.

    Defaults: MBSMC's paper gains with tanh made linear. Where |σ| ≪ 1, tanh σ ≈ σ (within
    1.5 % for |σ| ≤ 0.2), and MBSMC's q̈_d − (P1/P2)·ė − (P3/P2)·tanh σ with σ = P1·e + P2·ė
    becomes q̈_d − (P1/P2 + P3)·ė − (P1·P3/P2)·e: Kp = P1·P3/P2 = 6000 s⁻², Kd = P1/P2 + P3 =
    160 s⁻¹ (ωn = 77.5 rad/s, ζ = 1.03), derived here from :class:`SMCGains`' defaults. So
    ``ctc`` at its defaults is the paper's MBSMC without the sliding term's saturation: what
    the two do differently is the sliding mode's doing, not the model's.

    Our own PSO (same procedure, budget and seed as :class:`PIDGains`; Kp and Kd one scalar
    each, as they act through M(q), particle 0 at these defaults) found Kp 33 820 s⁻², Kd
    116.4 s⁻¹ (ζ = 0.32) at cost 8.87·10⁻⁴, against 2.54·10⁻³ for these defaults (MBSMC's at
    100/1/60: 2.60·10⁻³; its own PSO set: 9.5·10⁻⁴); 54 s wall. The defaults stay the
    paper-equivalent set, so ``ctc`` and ``mbsmc`` at their defaults differ only by the
    sliding term. Reproduce: ``python -m executive.control.tune --controller ctc --particles 10
    --iterations 10``.
    """

    kp: Annotated[_CTCKp | tuple[_CTCKp, _CTCKp, _CTCKp, _CTCKp, _CTCKp, _CTCKp],
                  _gain("stiffness: commanded acceleration per unit error, through M(q)", "1/s²", True,
                        f"< {_CTC_KP_MAX:g}: Kp·dt² < 4 at the fastest (10 kHz) control rate, beyond it the sampled "
                        "loop diverges at every rate a task can set")] = _PAPER.P1 * _PAPER.P3 / _PAPER.P2
    kd: Annotated[_CTCKd | tuple[_CTCKd, _CTCKd, _CTCKd, _CTCKd, _CTCKd, _CTCKd],
                  _gain("damping: commanded acceleration per unit velocity error, through M(q)", "1/s", True,
                        f"< {_CTC_KD_MAX:g}: Kd·dt < 2 at the fastest (10 kHz) control rate, beyond it the velocity "
                        "loop alone diverges at every rate a task can set")] = _PAPER.P1 / _PAPER.P2 + _PAPER.P3


class PIDGGains(PIDGains):
    """PID with gravity compensation (what an industrial arm's joint controller runs): PID's gains
    (N·m/rad, N·m/(rad·s), N·m·s/rad) on top of G(q) from the controller's model.

    Defaults: the same PSO, budget, seed and box as :class:`PIDGains` (the task's seed 7, 10
    particles × 10 iterations, two joint groups), run while these fields were still PID's gains,
    so particle 0 started at PID's defaults (cost 1.95·10⁻³ with G(q) added); best cost
    1.47·10⁻³ (PID's 6.6·10⁻³, MBSMC's at 100/1/60 2.60·10⁻³); 51 s wall. Reproduce: ``python -m
    executive.control.tune --controller pidg --particles 10 --iterations 10`` (particle 0 now
    starts at these gains).
    """

    kp: Annotated[NonNegGain, _gain("proportional gain", "N·m/rad", False)] = (2240.0, 2240.0, 2240.0, 148.9, 148.9, 148.9)
    ki: Annotated[NonNegGain, _gain("integral gain", "N·m/(rad·s)", False)] = (268.4, 268.4, 268.4, 1057.0, 1057.0, 1057.0)
    kd: Annotated[NonNegGain, _gain("derivative gain", "N·m·s/rad", False)] = (45.25, 45.25, 45.25, 0.4767, 0.4767, 0.4767)


#: The gains model of every registered law, by the name task files and the CLI use.
GAINS: Mapping[str, type[Frozen]] = MappingProxyType({"mbsmc": SMCGains, "nmbsmc": NMBSMCGains, "pid": PIDGains,
                                                      "ctc": CTCGains, "pidg": PIDGGains})
#: The controllers a task can name: the paper's three in its order, then the two baselines that
#: isolate MBSMC's sliding term (ctc: its model without the sliding mode) and PID's missing model (pidg).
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


class CTCSpec(Frozen):
    """``controller: {name: ctc, gains: {...}}``."""

    name: Literal["ctc"]
    gains: CTCGains = CTCGains()


class PIDGSpec(Frozen):
    """``controller: {name: pidg, gains: {...}}``."""

    name: Literal["pidg"]
    gains: PIDGGains = PIDGGains()


def _controller_tag(v: Any) -> str:
    """The law a ``controller`` section names; a section without ``name`` is the default MBSMC."""
    name = v.get("name", "mbsmc") if isinstance(v, dict) else getattr(v, "name", "mbsmc")
    return name if isinstance(name, str) and name in GAINS else "unknown"  # a list or mapping is no name either


#: The ``controller`` section: which registered law runs, and its gains (each law's own model,
#: so an unknown gain or a bad value is rejected with its key path, ``controller.gains.P4``).
ControllerSpec = Annotated[
    Union[Annotated[MBSMCSpec, Tag("mbsmc")], Annotated[NMBSMCSpec, Tag("nmbsmc")], Annotated[PIDSpec, Tag("pid")],
          Annotated[CTCSpec, Tag("ctc")], Annotated[PIDGSpec, Tag("pidg")]],
    Discriminator(_controller_tag, custom_error_type="controller_name",
                  custom_error_message=f"name: must be one of {', '.join(GAINS)}"),
]

_SPECS: Mapping[str, type[Frozen]] = MappingProxyType({"mbsmc": MBSMCSpec, "nmbsmc": NMBSMCSpec, "pid": PIDSpec,
                                                       "ctc": CTCSpec, "pidg": PIDGSpec})
if tuple(_SPECS) != CONTROLLER_NAMES:  # pragma: no cover - a definition fault, caught at import
    raise ImportError(f"controller sections {tuple(_SPECS)} differ from the gains' {CONTROLLER_NAMES}")


def controller_spec(name: str, gains: Frozen | None = None) -> MBSMCSpec | NMBSMCSpec | PIDSpec | CTCSpec | PIDGSpec:
    """The ``controller`` section for law ``name``, with ``gains`` or the law's defaults.

    Raises:
        KeyError: ``name`` is not a registered law.
    """
    cls = _SPECS[name]
    return cls(name=name) if gains is None else cls(name=name, gains=gains)  # type: ignore[return-value]


class ForcePulseSpec(Frozen):
    """A force applied at the TCP (world frame) from ``t`` for ``duration`` seconds."""

    t: Annotated[float, span(0, 3600, "s", "start after the tracking loop starts", "within an hour's run")]
    duration: Annotated[float, span(0, 60, "s", "how long it pushes", "a brush to a lean", lo_open=True)]
    force: Annotated[tuple[Annotated[float, Field(ge=-500, le=500)], Annotated[float, Field(ge=-500, le=500)],
                           Annotated[float, Field(ge=-500, le=500)]],
                     Field(description="the push at the TCP (N, world frame x, y, z); each within ±500 N: a person "
                                       "leaning on the arm pushes ≈ 100–300 N", json_schema_extra={"unit": "N"})]


class PlantSpec(Frozen):
    """How the simulated robot differs from the controller's model. Defaults: moderate (module docstring)."""

    #: an emulated payload (kg) for runs with nothing physical in the hand (tuning, bench/controllers.py):
    #: the plant applies its weight and inertial force at the TCP. The executive carries the real
    #: vessel in PyBullet and requires 0 here.
    payload_mass: Annotated[float, span(0, 5, "kg", "an emulated payload at the TCP (0 in a task)",
                                        "the UR5e's rated payload is 5 kg")] = 0.0
    payload_com_tcp: Annotated[tuple[Annotated[float, Field(ge=-0.5, le=0.5)], Annotated[float, Field(ge=-0.5, le=0.5)],
                                     Annotated[float, Field(ge=-0.5, le=0.5)]],
                               Field(description="the payload's centre of mass in the TCP frame (m); each within "
                                                 "±0.5 m: something held in the fingers", json_schema_extra={"unit": "m"})
                               ] = (0.0, 0.0, 0.0)
    model_payload_mass: Annotated[float, span(0, 5, "kg", "what the controller's model believes it holds",
                                              "the UR5e's rated payload is 5 kg")] = 0.0
    link_mass_scale: Annotated[float, span(0.5, 2.0, "", "plant link masses and inertias ÷ the URDF's",
                                           "CAD-vs-real spreads are ±10 %; a factor 2 either way is another arm")] = 1.05
    viscous: _six(0, 100, "N·m·s/rad", "viscous joint friction", "0 to a brake") = (0.5, 0.5, 0.3, 0.05, 0.05, 0.005)
    coulomb: _six(0, 50, "N·m", "Coulomb joint friction", "0 to a third of the large joints' 150 N·m") = (
        0.5, 0.5, 0.3, 0.05, 0.05, 0.005)
    encoder_noise: Annotated[float, span(0, 0.01, "rad", "std of the measured joint angle",
                                         "a 19-bit encoder is 1e-5 rad; 0.01 rad is a broken one")] = 1e-5
    velocity_noise: Annotated[float, span(0, 1, "rad/s", "std of the measured joint velocity",
                                          "0 to a third of the rated π rad/s")] = 5e-4
    in_hand_error: Annotated[float, span(0, 0.005, "m", "std per axis of the wrist camera's measurement of where "
                                         "the held vessel sits in the fingers",
                                         "fiducial/edge localisation at 0.3 m is good to ≈ 0.5 mm; 5 mm is a "
                                         "camera out of calibration")] = 0.0005
    hand_eye_error: Annotated[tuple[Annotated[float, Field(ge=0.0, le=0.01)], Annotated[float, Field(ge=0.0, le=0.05)]],
                              Field(description="the wrist camera's hand-eye calibration error, 1 σ per axis: "
                                                "[translation, rotation] (m, rad), 0–0.01 m and 0–0.05 rad; drawn once per "
                                                "run. A calibration on a ChArUco board over some twenty poses leaves "
                                                "≈ 0.2 mm and 0.03°; 1 cm or 3° is no calibration",
                                    json_schema_extra={"unit": "m, rad"})] = (0.0002, 0.0005)
    odometry_scale_error: Annotated[float, span(-0.1, 0.1, "", "the base's wheel odometry: measured travel ÷ true "
                                                "travel − 1 (a scene with docks only)",
                                                "mecanum rollers slip 1–3 %; 10 % is a flat tyre")] = 0.01
    odometry_yaw_error: Annotated[float, span(-0.1, 0.1, "", "… measured turn ÷ true turn − 1",
                                              "as the travel; turning slips more than driving straight")] = 0.01
    delay_cycles: Annotated[int, Field(ge=0, le=50, description="whole control cycles between command and joint; "
                                                                "0–50: 50 ms would make any law here unstable")] = 1
    pulses: Annotated[tuple[ForcePulseSpec, ...], Field(max_length=100, description="pushes at the TCP (at most 100)")
                      ] = (ForcePulseSpec(t=5.0, duration=0.1, force=(3.0, 0.0, 0.0)),)

    @classmethod
    def ideal(cls) -> "PlantSpec":
        """The plant the model describes exactly: every knob zero."""
        return cls(payload_mass=0.0, link_mass_scale=1.0, viscous=(0.0,) * 6, coulomb=(0.0,) * 6,
                   encoder_noise=0.0, velocity_noise=0.0, in_hand_error=0.0, hand_eye_error=(0.0, 0.0),
                   odometry_scale_error=0.0, odometry_yaw_error=0.0, delay_cycles=0, pulses=())
