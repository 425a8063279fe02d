"""Benchmark the three laws on the same 10 s multi-joint reference under the default plant mismatch.

    python bench/controllers.py [--task tasks/electrolyte_transfer.yaml]

Gains: each law's defaults — MBSMC the paper's 100/1/60 (its PSO result); NMBSMC and PID
the PSO results of :mod:`executive.control.tune`, on the same loop the tasks run
(:mod:`executive.control.loop`) — NMBSMC at the paper's 100/1/60 is also run and printed:
it is unstable on wrist 3 at 1 kHz (see the printed figures).
Prints per-joint figures, then one JSON line keyed mbsmc / nmbsmc / pid with:

    joint_rmse_max          max over joints of RMSE(q − q_d), rad
    steady_state_error_max  max over joints of mean |e| over the last 1 s (reference at rest), rad
    effort                  ∫ Σ_j τ_j² dt, N²·m²·s
    chattering              max over joints of mean |Δ²τ_j| (1 kHz samples), N·m
    saturation_fraction     fraction of cycles with any joint's command clipped
    us_per_call             the control law alone (Controller.torque on the logged states), µs
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from executive.control import make
from executive.control.tune import DEFAULT_TASK, TrackingRun, run
from executive.evaluation.tracking import torque_second_difference
from executive.motion.smoothing import excursion
from executive.sim.model import ArmModel
from executive.task.spec import load_task


def us_per_call(name: str, gains, log: TrackingRun, model: ArmModel, reps: int = 3) -> float:
    c = make(name, gains, model)
    r, dt = log.reference, log.reference.dt
    n = min(log.t.size, 5000)
    q, qd, rq, rqd, rqdd = log.q[:n], log.qd[:n], r.q[:n], r.qd[:n], r.qdd[:n]
    best = np.inf
    for _ in range(reps):
        c.reset()
        law = c.torque
        t0 = time.perf_counter()
        for k in range(n):
            law(q[k], qd[k], rq[k], rqd[k], rqdd[k], dt)
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    return best


def figures(log: TrackingRun) -> dict[str, float | list[float]]:
    rest = log.t > log.t[-1] - 1.0
    e = log.error
    rmse = log.joint_rmse()
    sse = np.mean(np.abs(e[rest]), axis=0)
    return {
        "joint_rmse": rmse.tolist(), "joint_rmse_max": float(rmse.max()),
        "steady_state_error": sse.tolist(), "steady_state_error_max": float(sse.max()),
        "effort": float(log.effort().sum()), "chattering_joint": torque_second_difference(log.tau).tolist(),
        "chattering": float(torque_second_difference(log.tau).max()), "saturation_fraction": log.saturation_fraction(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", default=str(DEFAULT_TASK))
    a = ap.parse_args()
    task = load_task(a.task)
    home = np.array(task.scene.robot.home)
    ref = excursion(home, dt=task.sim.time_step, duration=10.0)
    model = ArmModel()
    runs = {"mbsmc": None, "nmbsmc": None, "pid": None, "nmbsmc@paper": {"P1": 100.0, "P2": 1.0, "P3": 60.0}}
    out: dict[str, dict] = {}
    np.set_printoptions(linewidth=140, formatter={'float': '{:.2e}'.format})
    print(f"reference: {ref.duration:.1f} s excursion around home, plant: {task.plant!r}")
    for key, gains in runs.items():
        name = key.split("@")[0]
        t0 = time.perf_counter()
        log = run(name, gains, task, ref)
        wall = time.perf_counter() - t0
        f = figures(log)
        f["us_per_call"] = us_per_call(name, gains, log, model)
        f["us_per_cycle_loop"] = wall / log.t.size * 1e6
        print(f"\n{key}  gains={gains or 'defaults'}")
        print(f"  joint RMSE (rad)       {np.array(f['joint_rmse'])}  max {f['joint_rmse_max']:.2e}")
        print(f"  steady-state |e| (rad) {np.array(f['steady_state_error'])}  max {f['steady_state_error_max']:.2e}")
        print(f"  chattering (N·m)       {np.array(f['chattering_joint'])}")
        print(f"  effort {f['effort']:.4g} N²m²s  saturation {f['saturation_fraction']:.3f}  "
              f"law {f['us_per_call']:.2f} µs/call  loop {f['us_per_cycle_loop']:.0f} µs/cycle")
        out[key] = f
    keys = ("joint_rmse_max", "steady_state_error_max", "effort", "chattering", "saturation_fraction", "us_per_call")
    print(json.dumps({k: {m: round(out[k][m], 8) for m in keys} for k in ("mbsmc", "nmbsmc", "pid")}))


if __name__ == "__main__":
    main()
