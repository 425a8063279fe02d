"""Where the physics time of an episode goes: the bare step in each phase, and what each solver setting would buy.

    python bench/physics.py [--task PATH] [--controller NAME] [--steps N] [--reps R]

Runs one episode and, at a few cycles into chosen sub-states (a free transit, the sash lift,
the carry, the set-down, the sash lowering, the return home), freezes the world
(``saveState``) and times ``stepSimulation`` alone from that exact state: ``--steps`` steps,
the arm's last torque command re-sent before each (untimed), ``--reps`` rounds with the
variants interleaved, the median step of the best round. Variants change one solver setting
each against the task's: solver iterations, residual threshold, pyramid instead of cone
friction, no finger gear; one is a diagnosis, not a setting (fingers ten times as heavy: what
the sash grip's convergence depends on, :meth:`_Probe._finger_mass`). Then the state is
restored and the episode goes on. Timing from one frozen state removes the run-to-run noise
that per-step medians of whole episodes carry (the scene differs between phases; a variant at
one state is compared with the default at the same state). A variant's cost figure says
nothing of its accuracy: see the note of the issue for the force and slip each one gives up.

Each variant also runs ``--steps`` untimed steps from the same state with Bullet's solver
analytics on (``reportSolverAnalytics``: per island, the iterations used and the residual
left): ``iterations`` is their median (the largest island's), ``converged`` the share of steps
whose every island reached the residual threshold before the iteration cap. A solve that
stops at its cap returns forces that are not converged, so this is an accuracy figure too.

Prints a table, then a final JSON line: per phase, the contact count and, per variant,
``us_per_step``, ``iterations`` and ``converged``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from executive.execution.runner import run_task
from executive.sim import world as world_module
from executive.task.spec import load_task

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"
#: (sub-state, cycles into it) where the world is frozen and timed; the first entry of each
PHASES = (("plan_to_vessel", 1000), ("lift_sash", 2000), ("carry_to_holder", 2000),
          ("lower_into_holder", 800), ("lower_sash", 2000), ("return_home", 1000))


class _Probe:
    """Wraps ``stepSimulation``; at each phase's cycle it times the variants from the frozen state."""

    def __init__(self, pb, task, steps: int, reps: int) -> None:
        self.pb, self.task, self.steps, self.reps = pb, task, steps, reps
        self.step = pb.stepSimulation
        self.episode = None
        self.seen: dict[str, int] = {}
        self.results: dict[str, dict] = {}
        self._torque = None
        self._set_array = pb.setJointMotorControlArray

    def set_array(self, *args, **kwargs):
        if len(args) > 2 and args[2] == self.pb.TORQUE_CONTROL:
            self._torque = (args, kwargs)
        return self._set_array(*args, **kwargs)

    def __call__(self, *args, **kwargs):
        ep = self.episode
        if ep is not None:
            name = ep.substate_name
            n = self.seen[name] = self.seen.get(name, 0) + 1
            for phase, at in PHASES:
                if name == phase and n == at and phase not in self.results:
                    self.results[phase] = self._time(kwargs.get("physicsClientId", 0))
        return self.step(*args, **kwargs)

    def _variants(self, cid: int):
        """name → (setup(on), residual): one solver change against the task's settings (``on``), then undone, and
        the residual threshold the solver runs to under it."""
        pb, sim = self.pb, self.task.sim
        gear = pb.getConstraintUniqueId(0, physicsClientId=cid)  # the world's one constraint: the finger gear
        gear_force = pb.getConstraintInfo(gear, physicsClientId=cid)[10]  # its maxAppliedForce, as the world set it
        task = {"numSolverIterations": sim.solver_iterations, "solverResidualThreshold": sim.solver_residual,
                "enableConeFriction": 1}

        def engine(key: str, value):
            setup = lambda on: pb.setPhysicsEngineParameter(**{key: value if on else task[key]},  # noqa: E731
                                                            physicsClientId=cid)
            return setup, value if key == "solverResidualThreshold" else sim.solver_residual

        return {
            "default": (lambda on: None, sim.solver_residual),
            "iterations_300": engine("numSolverIterations", 300),  # how many a converged solve needs
            "iterations_50": engine("numSolverIterations", 50),
            "iterations_20": engine("numSolverIterations", 20),
            "residual_1e-5": engine("solverResidualThreshold", 1e-5),
            "residual_1e-4": engine("solverResidualThreshold", 1e-4),
            "pyramid_friction": engine("enableConeFriction", 0),
            "no_finger_gear": (lambda on: pb.changeConstraint(gear, maxForce=0.0 if on else gear_force,
                                                              physicsClientId=cid), sim.solver_residual),
            "fingers_10x_mass": (self._finger_mass(cid, 10.0), sim.solver_residual),
        }

    def _finger_mass(self, cid: int, factor: float):
        """A diagnosis, not a setting: each finger ``factor`` times as heavy. The sash grip's solve is slow
        because a 46 g finger, light along its stroke, squeezes a handle that cannot move that way; a real
        finger also carries its drive's reflected inertia, which Bullet's multibodies have no joint armature
        for, and a heavier link also weighs more (0.83 kg at 10×), so this shows the cause, not a fix."""
        pb, w = self.pb, self.episode.world
        robot = w.ids("robot")
        links = [w.ids("robot", n) for n in ("hande_left_finger", "hande_right_finger")]
        mass = {li: pb.getDynamicsInfo(robot, li, physicsClientId=cid)[0] for li in links}

        def setup(on: bool) -> None:
            for li in links:
                pb.changeDynamics(robot, li, mass=mass[li] * (factor if on else 1.0), physicsClientId=cid)
        return setup

    def _solves(self, cid: int, state: int, setup, residual: float) -> tuple[int, float]:
        """(median iterations, share converged) of ``steps`` steps from ``state`` under ``setup``, untimed."""
        pb, args, kwargs = self.pb, *self._torque
        pb.restoreState(state, physicsClientId=cid)
        setup(True)
        pb.setPhysicsEngineParameter(reportSolverAnalytics=1, physicsClientId=cid)
        iterations, converged = [], 0
        for _ in range(self.steps):
            self._set_array(*args, **kwargs)
            islands = self.step(physicsClientId=cid) or ()
            iterations.append(max((i["numIterationsUsed"] for i in islands), default=0))
            converged += all(i["remainingResidual"] <= residual for i in islands)
        pb.setPhysicsEngineParameter(reportSolverAnalytics=0, physicsClientId=cid)
        setup(False)
        return int(statistics.median(iterations)), converged / self.steps

    def _time(self, cid: int) -> dict:
        pb, clock = self.pb, time.perf_counter
        state = pb.saveState(physicsClientId=cid)
        args, kwargs = self._torque
        variants = self._variants(cid)
        best: dict[str, float] = {}
        for _ in range(self.reps):
            for name, (setup, _) in variants.items():
                pb.restoreState(state, physicsClientId=cid)
                setup(True)
                t = []
                for _ in range(self.steps):
                    self._set_array(*args, **kwargs)
                    t0 = clock()
                    self.step(physicsClientId=cid)
                    t.append(clock() - t0)
                setup(False)
                med = statistics.median(t) * 1e6
                best[name] = min(best.get(name, med), med)
        solves = {name: self._solves(cid, state, setup, residual) for name, (setup, residual) in variants.items()}
        pb.restoreState(state, physicsClientId=cid)
        contacts = len(pb.getContactPoints(physicsClientId=cid))
        pb.removeState(state, physicsClientId=cid)
        return {"contacts": contacts, **{k: {"us_per_step": round(v, 1), "iterations": solves[k][0],
                                             "converged": round(solves[k][1], 2)} for k, v in best.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", type=Path, default=TASK)
    ap.add_argument("--controller", default="mbsmc")
    ap.add_argument("--steps", type=int, default=100, help="timed steps per variant and round")
    ap.add_argument("--reps", type=int, default=5, help="rounds (the best round's median counts)")
    args = ap.parse_args()
    task = load_task(args.task)
    pb = world_module.pb
    probe = _Probe(pb, task, args.steps, args.reps)
    saved = pb.stepSimulation, pb.setJointMotorControlArray
    pb.stepSimulation, pb.setJointMotorControlArray = probe, probe.set_array

    def on_episode(ep) -> None:
        probe.episode = ep

    try:
        r = run_task(task, controller=args.controller, metrics=False, keep_log=False, on_episode=on_episode)
    finally:
        pb.stepSimulation, pb.setJointMotorControlArray = saved
    names = list(next(iter(probe.results.values())).keys())[1:] if probe.results else []
    print("µs per step, median solver iterations and share of steps converged, by variant")
    print(f"{'phase':18s} {'contacts':>8s} " + " ".join(f"{n:>22s}" for n in names))
    for phase, res in probe.results.items():
        cells = (f"{res[n]['us_per_step']:7.1f} µs {res[n]['iterations']:3d} it {res[n]['converged']:4.0%}"
                 for n in names)
        print(f"{phase:18s} {res['contacts']:8d} " + " ".join(f"{c:>22s}" for c in cells))
    print(json.dumps({"controller": r.controller, "success": r.success, "steps": args.steps, "reps": args.reps,
                      "phases": probe.results}))


if __name__ == "__main__":
    main()
