"""Wall time, real-time factor and the per-cycle cost split of one episode, planning included.

    python bench/episode.py [--task PATH] [--controller NAME] [--no-split]

Run 1 (the figures of record) times only ``stepSimulation`` (two clock reads a cycle), so in
one run it gives the whole cycle, the bare physics step of the same scene states, and their
difference, the per-cycle overhead. Run 2 (skipped with ``--no-split``) also times each part
of the cycle — state read, encoders, control law, monitors and step checks, plant, logging —
with wrappers that add about a microsecond each, so its parts are for where-does-it-go only.
Peak RSS is the process's own after run 1 (imports included). The floor (:func:`_floor`) is
what the calls a cycle cannot do without cost in a bare loop (nothing of ours but two
conversions); what the overhead has above it is the Python around those calls. Prints the
step table's essentials, then a final JSON line.
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from collections import defaultdict
from pathlib import Path

from executive.sim import world as world_module
from executive.task.spec import load_task

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"


class _Clock:
    """Accumulates wall time per label around wrapped callables."""

    def __init__(self) -> None:
        self.total: dict[str, float] = defaultdict(float)

    def wrap(self, label: str, fn):
        total, clock = self.total, time.perf_counter

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                total[label] += clock() - t0

        return timed


def _run(task, controller: str, split: bool):
    from executive.control.loop import ControlLoop
    from executive.execution import episode as episode_module
    from executive.execution.runner import run_task

    clock = _Clock()
    pb = world_module.pb
    step_sim = pb.stepSimulation
    pb.stepSimulation = clock.wrap("physics", step_sim)
    originals = {}
    if split:
        original_init = episode_module.Episode.__init__

        def init(self, *a, **kw):
            original_init(self, *a, **kw)
            w, p, c, m = self.world, self.plant, self.controller, self.monitor
            w.arm_state = clock.wrap("state_read", w.arm_state)
            p.measure = clock.wrap("encoders", p.measure)
            c.torque = clock.wrap("control_law", c.torque)
            p.actuate = clock.wrap("plant_and_physics", p.actuate)
            m.sample = clock.wrap("monitors", m.sample)
            m.check = clock.wrap("monitors", m.check)
            self.loop = ControlLoop(p, c, self.log)

        originals["init"] = original_init
        episode_module.Episode.__init__ = init
        loop_run = ControlLoop.run
        ControlLoop.run = clock.wrap("loop", loop_run)
        originals["loop"] = loop_run
    try:
        t0 = time.perf_counter()
        r = run_task(task, controller=controller, metrics=False, keep_log=False)
        wall = time.perf_counter() - t0
    finally:
        pb.stepSimulation = step_sim
        if split:
            episode_module.Episode.__init__ = originals["init"]
            ControlLoop.run = originals["loop"]
    return r, wall, clock.total


def _floor(task, cycles: int = 5000) -> dict[str, float]:
    """The least a Python cycle can cost above its physics step: the calls alone, and the two conversions they need.

    A bare loop on the task's start state makes each call a cycle needs, as a one-liner, and
    steps: the arm-state read, one inverse dynamics (Pinocchio's ``rnea``: gravity
    compensation, MBSMC's whole model), the torque write, the sash counterweight, the vessel's
    pose and velocity, the contact list. Timed around the step, as run 1 is; best of 3 loops.
    Between two physics steps the caches are cold, so each call costs more here than alone in
    a tight loop; this is the floor the episode's overhead is compared with.
    """
    import numpy as np
    import pinocchio as pin

    from executive.execution.episode import Episode

    pb, clock = world_module.pb, time.perf_counter
    ep = Episode(task)
    w = ep.world
    cid, robot, arm, vessel, station, sash = w._c, w.robot, w.arm, w.vessel, w.station, w._sash
    counterweight, origin = w._counterweight_vec, (0.0, 0.0, 0.0)
    model, data, zero = ep.arm.model, ep.arm.model.createData(), np.zeros(6)
    best = None
    for _ in range(3):
        t_step = 0.0
        t0 = clock()
        for _ in range(cycles):
            q = np.array([s[0] for s in pb.getJointStates(robot, arm, physicsClientId=cid)])
            tau = pin.rnea(model, data, q, zero, zero)
            pb.setJointMotorControlArray(robot, arm, pb.TORQUE_CONTROL, forces=tau.tolist(), physicsClientId=cid)
            pb.applyExternalForce(station, sash, counterweight, origin, pb.LINK_FRAME, physicsClientId=cid)
            pb.getBasePositionAndOrientation(vessel, physicsClientId=cid)
            pb.getBaseVelocity(vessel, physicsClientId=cid)
            pb.getContactPoints(physicsClientId=cid)
            t1 = clock()
            pb.stepSimulation(physicsClientId=cid)
            t_step += clock() - t1
        wall = clock() - t0
        run = {"us_floor_per_cycle": (wall - t_step) / cycles * 1e6, "us_floor_physics_per_cycle": t_step / cycles * 1e6}
        if best is None or run["us_floor_per_cycle"] < best["us_floor_per_cycle"]:
            best = run
    ep.close()
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", type=Path, default=TASK)
    ap.add_argument("--controller", default="mbsmc")
    ap.add_argument("--no-split", action="store_true", help="skip the instrumented second run")
    args = ap.parse_args()
    task = load_task(args.task)
    r, wall, t = _run(task, args.controller, split=False)
    peak_rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    for s in r.steps:
        print(f"{s.name:16s} {s.reason.value:16s} {s.t_end - s.t_start:6.1f} s sim  planning {s.plan_time_s:5.2f} s")
    cycles = round(r.sim_time_s / task.sim.time_step)
    us_cycle = (wall - r.plan_time_s) / cycles * 1e6
    us_physics = t["physics"] / cycles * 1e6
    out = {"controller": r.controller, "success": r.success, "sim_time_s": round(r.sim_time_s, 3),
           "wall_time_s": round(wall, 3), "rtf": round(r.sim_time_s / wall, 2), "plan_time_s": round(r.plan_time_s, 3),
           "cycles": cycles, "us_per_cycle": round(us_cycle, 1), "us_physics_per_cycle": round(us_physics, 1),
           "us_overhead_per_cycle": round(us_cycle - us_physics, 1), "peak_rss_mb": round(peak_rss_mb, 1)}
    print(f"whole cycle {us_cycle:.1f} µs = physics {us_physics:.1f} µs + overhead {us_cycle - us_physics:.1f} µs; "
          f"planning {r.plan_time_s:.2f} s; RTF {out['rtf']:.2f}; peak RSS {peak_rss_mb:.0f} MB")
    out.update({k: round(v, 1) for k, v in _floor(task).items()})
    print(f"floor: the calls alone in a bare loop on the start state cost {out['us_floor_per_cycle']:.1f} µs a cycle "
          f"above its {out['us_floor_physics_per_cycle']:.1f} µs step")
    if not args.no_split:
        r2, wall2, t2 = _run(task, args.controller, split=True)
        n = round(r2.sim_time_s / task.sim.time_step)
        us = {k: v / n * 1e6 for k, v in t2.items()}
        parts = {
            "physics": us["physics"],
            "plant": us["plant_and_physics"] - us["physics"],
            "state_read": us["state_read"],
            "encoders": us["encoders"],
            "control_law": us["control_law"],
            "monitors_and_checks": us["monitors"],
        }
        parts["logging_and_loop"] = us["loop"] - sum(parts.values())
        print("split (instrumented run, µs per cycle): " + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()))
        out["split_us_per_cycle"] = {k: round(v, 1) for k, v in parts.items()}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
