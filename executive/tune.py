"""Particle-swarm tuning of any registered controller's gains under the plant mismatch.

Cost of a gain set (one simulated run on a fresh World, the task's plant mismatch, its seed):

    J = max_j RMSE_j                              (rad, the paper's headline figure)
      + w_effort  · mean_j ∫(τ_j/τ_max,j)² dt / T  (dimensionless mean-square torque fraction)
      + w_chatter · mean_j mean|Δ²τ_j| / τ_max,j   (dimensionless chattering index)

A run whose error passes ``abort_error`` (0.3 rad) stops and costs 10 + the unrun fraction,
so the swarm learns the unstable region without paying for it. Gains are searched in log
space inside per-law bounds (:data:`SPACES`); PID gains form two groups (θ1–θ3 and θ4–θ6,
whose inertias differ by ~100×), the SMC laws keep the paper's three scalars. Particle 0
starts at the law's current defaults, the rest uniformly; inertia 0.72, c1 = c2 = 1.49
(Clerc's constriction values), velocity clamped to 20 % of the box. Everything random comes
from one ``numpy.random.Generator`` seeded by ``--seed``.

    python -m executive.tune --controller mbsmc --particles 8 --iterations 8

prints the best gains as a YAML ``controller`` snippet (progress goes to stderr).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from executive.control import REGISTRY, make
from executive.control.config import PlantSpec
from executive.model import ArmModel
from executive.plant import Plant
from executive.scene import build_scene
from executive.spec import SceneSpec, SimSpec, load_yaml, validate
from executive.tracking import Reference, TrackingLog, chattering, track
from executive.world import TORQUE_LIMITS, World

__all__ = ["TUNED", "Task", "Dimension", "SPACES", "load_task", "tuning_reference", "run", "cost", "pso", "tune", "main"]

#: PSO results (default task and mismatch, seed 7, 10 particles × 10 iterations, default weights).
#: MBSMC's is reported only; its defaults stay the paper's 100/1/60, which meet every threshold.
TUNED: Mapping[str, dict[str, Any]] = {
    "mbsmc": {"P1": 126.0, "P2": 0.6447, "P3": 158.9},
    "nmbsmc": {"P1": (9.481,) * 3 + (12.93,) * 3, "P2": (0.02863,) * 3 + (0.03414,) * 3,
               "P3": (1000.0,) * 3 + (20.19,) * 3},
    "pid": {"kp": (3790.0,) * 3 + (155.6,) * 3, "ki": (381.1,) * 3 + (206.6,) * 3, "kd": (118.7,) * 3 + (0.4962,) * 3},
}
DEFAULT_TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"
ARM, WRIST, ALL = (0, 1, 2), (3, 4, 5), (0, 1, 2, 3, 4, 5)


@dataclass(frozen=True, slots=True)
class Task:
    """The parts of a task file a tracking run needs."""

    scene: SceneSpec
    sim: SimSpec
    plant: PlantSpec
    seed: int


def load_task(path: str | Path = DEFAULT_TASK) -> Task:
    """Scene, sim, plant (the file's ``plant`` section, carrying the scene's vessel as an emulated payload) and seed."""
    doc, _ = load_yaml(path)
    src = str(path)
    plant = validate(PlantSpec, doc["plant"], src) if "plant" in doc else PlantSpec()
    scene = validate(SceneSpec, doc["scene"], src)
    # no vessel is physically in the hand here: emulate carrying it as the task would
    plant = plant.model_copy(update={"payload_mass": scene.vessel.mass})
    return Task(scene, validate(SimSpec, doc.get("sim", {}), src), plant, int(doc.get("seed", 0)))


def tuning_reference(home: np.ndarray, dt: float) -> Reference:
    """A short (3 s) multi-joint move for tuning: home → the excursion's first waypoint → home."""
    full = Reference.excursion(home, dt=dt, duration=None)
    h = np.asarray(home, float)
    a = full.q[np.argmax(np.linalg.norm(full.q - h, axis=1))]  # the farthest point: waypoint A
    return Reference.through([h, a, h], dt=dt, v_max=0.8, a_max=2.0, j_max=10.0, duration=3.0)


def run(name: str, gains: Mapping[str, Any] | None, task: Task, reference: Reference, *,
        plant: PlantSpec | None = None, seed: int | None = None, abort_error: float | None = None,
        **options: Any) -> TrackingLog:
    """One tracking run of a registered law on a fresh World under the (task's) plant mismatch."""
    spec = task.plant if plant is None else plant
    with World(build_scene(task.scene), task.sim) as world:
        pl = Plant(spec, world, rng=np.random.default_rng(task.seed if seed is None else seed))
        model = ArmModel(payload=pl.model_payload())
        ctrl = make(name, gains, model, **options)
        return track(world, ctrl, reference, pl, abort_error=abort_error)


def cost(log: TrackingLog, n_planned: int, *, w_effort: float, w_chatter: float) -> float:
    """The tuning cost of one run (module docstring)."""
    if log.aborted:
        return 10.0 + 1.0 - log.t.size / n_planned
    T = log.t.size * log.reference.dt
    rmse = float(np.max(log.joint_rmse()))
    effort = float(np.mean(np.sum((log.tau / TORQUE_LIMITS) ** 2, axis=0) * log.reference.dt) / T)
    chat = float(np.mean(chattering(log.tau) / TORQUE_LIMITS))
    return rmse + w_effort * effort + w_chatter * chat


@dataclass(frozen=True, slots=True)
class Dimension:
    """One searched coordinate: ``gain`` for the joints in ``joints``, log-uniform in [lo, hi]."""

    gain: str
    joints: tuple[int, ...]
    lo: float
    hi: float


SPACES: Mapping[str, tuple[Dimension, ...]] = {
    "mbsmc": (Dimension("P1", ALL, 1.0, 1000.0), Dimension("P2", ALL, 0.05, 20.0), Dimension("P3", ALL, 1.0, 1000.0)),
    "nmbsmc": (Dimension("P1", ARM, 1.0, 1e5), Dimension("P1", WRIST, 0.1, 1e4),
               Dimension("P2", ARM, 1e-4, 10.0), Dimension("P2", WRIST, 1e-4, 10.0),
               Dimension("P3", ARM, 0.1, 1000.0), Dimension("P3", WRIST, 0.01, 100.0)),
    "pid": (Dimension("kp", ARM, 10.0, 1e5), Dimension("kp", WRIST, 1.0, 1e4),
            Dimension("ki", ARM, 1.0, 1e6), Dimension("ki", WRIST, 0.1, 1e5),
            Dimension("kd", ARM, 0.1, 1e3), Dimension("kd", WRIST, 1e-3, 100.0)),
}


def gains_of(space: tuple[Dimension, ...], x: np.ndarray) -> dict[str, float | tuple[float, ...]]:
    """Unit-box point → gains (scalar when a gain's dimension covers all joints, else per joint)."""
    per: dict[str, list[float]] = {}
    out: dict[str, float | tuple[float, ...]] = {}
    for d, u in zip(space, x):
        v = float(np.exp(np.log(d.lo) + u * (np.log(d.hi) - np.log(d.lo))))
        v = float(f"{v:.4g}")
        if d.joints == ALL:
            out[d.gain] = v
        else:
            per.setdefault(d.gain, [0.0] * 6)
            for j in d.joints:
                per[d.gain][j] = v
    out.update({k: tuple(v) for k, v in per.items()})
    return out


def unit_of(space: tuple[Dimension, ...], gains: Any) -> np.ndarray:
    """Gains model → unit-box point (clipped into the box)."""
    x = []
    for d in space:
        g = np.broadcast_to(np.asarray(getattr(gains, d.gain), float), 6)[d.joints[0]]
        x.append((np.log(g) - np.log(d.lo)) / (np.log(d.hi) - np.log(d.lo)))
    return np.clip(np.array(x), 0.0, 1.0)


def pso(f: Callable[[np.ndarray], float], dim: int, *, rng: np.random.Generator, particles: int, iterations: int,
        x0: np.ndarray | None = None, inertia: float = 0.72, c1: float = 1.49, c2: float = 1.49,
        log: Callable[[str], None] = lambda s: None) -> tuple[np.ndarray, float]:
    """Minimise ``f`` over the unit box [0, 1]^dim; returns (best point, best cost)."""
    x = rng.uniform(0.0, 1.0, (particles, dim))
    if x0 is not None:
        x[0] = x0
    v = rng.uniform(-0.1, 0.1, (particles, dim))
    fx = np.array([f(p) for p in x])
    pbest, pcost = x.copy(), fx.copy()
    g = int(np.argmin(pcost))
    log(f"iter 0: best {pcost[g]:.6g}")
    for it in range(1, iterations + 1):
        r1, r2 = rng.uniform(size=(2, particles, dim))
        v = inertia * v + c1 * r1 * (pbest - x) + c2 * r2 * (pbest[g] - x)
        v = np.clip(v, -0.2, 0.2)
        x = np.clip(x + v, 0.0, 1.0)
        fx = np.array([f(p) for p in x])
        better = fx < pcost
        pbest[better], pcost[better] = x[better], fx[better]
        g = int(np.argmin(pcost))
        log(f"iter {it}: best {pcost[g]:.6g}")
    return pbest[g], float(pcost[g])


def tune(name: str, task: Task, *, seed: int, particles: int = 8, iterations: int = 8, w_effort: float = 1e-3,
         w_chatter: float = 0.1, abort_error: float = 0.3, reference: Reference | None = None,
         log: Callable[[str], None] = lambda s: None) -> tuple[dict[str, Any], float]:
    """PSO over ``name``'s gains; returns (best gains, best cost)."""
    space = SPACES[name]
    ref = reference if reference is not None else tuning_reference(np.array(task.scene.robot.home), task.sim.time_step)
    n = ref.q.shape[0]

    def f(x: np.ndarray) -> float:
        g = gains_of(space, x)
        c = cost(run(name, g, task, ref, abort_error=abort_error), n, w_effort=w_effort, w_chatter=w_chatter)
        log(f"  {g} -> {c:.6g}")
        return c

    x0 = unit_of(space, REGISTRY[name].Gains())
    best, c = pso(f, len(space), rng=np.random.default_rng(seed), particles=particles, iterations=iterations,
                  x0=x0, log=log)
    return gains_of(space, best), c


def _yaml(name: str, gains: Mapping[str, Any], c: float) -> str:
    lines = [f"# PSO cost {c:.6g}", "controller:", f"  name: {name}", "  gains:"]
    for k, v in gains.items():
        lines.append(f"    {k}: {list(v) if isinstance(v, tuple) else v}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m executive.tune", description=__doc__.split("\n\n")[0])
    ap.add_argument("--controller", required=True, choices=sorted(SPACES))
    ap.add_argument("--task", default=str(DEFAULT_TASK))
    ap.add_argument("--particles", type=int, default=8)
    ap.add_argument("--iterations", type=int, default=8)
    ap.add_argument("--seed", type=int, default=None, help="default: the task's seed")
    ap.add_argument("--w-effort", type=float, default=1e-3)
    ap.add_argument("--w-chatter", type=float, default=0.1)
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    task = load_task(a.task)
    log = (lambda s: None) if a.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    gains, c = tune(a.controller, task, seed=task.seed if a.seed is None else a.seed, particles=a.particles,
                    iterations=a.iterations, w_effort=a.w_effort, w_chatter=a.w_chatter, log=log)
    print(_yaml(a.controller, gains, c))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
