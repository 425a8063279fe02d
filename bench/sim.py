"""Physics step cost of the full lab cell at 1 kHz with the arm under gravity compensation.

Each measured step = state read (q, q̇) + G(q) from Pinocchio + torque write + physics step.
Prints figures, then a final JSON line: us_per_step (median over blocks), rtf, and the
split between the PyBullet step alone and the full loop.

    python bench/sim.py [--steps N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from executive.sim.model import ArmModel
from executive.sim.scene import build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec, SimSpec
from executive.sim.world import World

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--block", type=int, default=1000)
    args = ap.parse_args()
    doc, _ = load_yaml(TASK)
    scene, sim = validate(SceneSpec, doc["scene"], str(TASK)), validate(SimSpec, doc["sim"], str(TASK))
    model = ArmModel()
    results = {}
    for sleeping in (True, False):
        world = World(build_scene(scene), sim.model_copy(update={"sleeping": sleeping}))
        blocks = []
        for _ in range(args.steps // args.block):
            t0 = time.perf_counter()
            for _ in range(args.block):
                q, _qd = world.arm_state()
                world.step(model.gravity(q))
            blocks.append((time.perf_counter() - t0) / args.block * 1e6)
        drift = float(np.abs(world.arm_state()[0] - np.array(scene.robot.home)).max())
        world.close()
        results[sleeping] = (statistics.median(blocks), drift)
        print(f"sleeping={sleeping!s:5}  median {statistics.median(blocks):6.1f} us/step  "
              f"(min block {min(blocks):.1f}, max {max(blocks):.1f})  drift {drift:.1e} rad")
    us = results[sim.sleeping][0]
    print(json.dumps({"us_per_step": round(us, 2), "rtf": round(1e6 * sim.time_step / us, 2),
                      "us_per_step_no_sleeping": round(results[False][0], 2),
                      "steps": args.steps, "time_step_s": sim.time_step}))


if __name__ == "__main__":
    main()
