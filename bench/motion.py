"""Motion pipeline benchmark: IK (ours vs PyBullet's), collision checks, RRT*, smoothing.

Prints figures, then one JSON line. PyBullet is imported here (outside the package) only
to compare with its built-in ``calculateInverseKinematics`` on a DIRECT client of its own.
RRT* figures: the task's six transits × ``--runs`` seeds; ``rrt_first_solution_median_ms``
and ``rrt_plan_median_ms`` over the runs where the straight edge was blocked and RRT* ran.
Usage: python bench/motion.py [--runs N]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pinocchio as pin
import pybullet as p

from executive.sim.model import ArmModel
from executive.motion import CollisionChecker, Planner, pose, smooth, solve_ik
from executive.task.motion import SmoothingConfig
from executive.robot import ROBOT_URDF
from executive.sim.scene import build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec

R_HANDLE = np.column_stack([[0, 0, 1], [0, -1, 0], [1, 0, 0]]).astype(float)
R_VESSEL = np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]]).astype(float)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=10, help="seeds per task query")
    ap.add_argument("--poses", type=int, default=500)
    args = ap.parse_args()
    doc, _ = load_yaml("tasks/electrolyte_transfer.yaml")
    spec = validate(SceneSpec, doc["scene"], "tasks/electrolyte_transfer.yaml")
    lay = build_scene(spec)
    c, arm = CollisionChecker(lay), ArmModel()
    home = np.array(spec.robot.home)
    rng = np.random.default_rng(0)
    Q = []
    while len(Q) < args.poses:
        q = rng.uniform(-np.pi, np.pi, 6)
        if c.is_valid(q):
            Q.append(q)
    targets = [arm.fk(q) for q in Q]
    ok, ts = 0, []
    for k, (pt, R) in enumerate(targets):
        t = time.perf_counter()
        out, _ = solve_ik(arm, pose(pt, R), home, seed=k)
        ts.append(time.perf_counter() - t)
        ok += out.success
    ik_rate, ik_ms = ok / len(targets), 1e3 * float(np.median(ts))
    # PyBullet's IK on the same poses, same tolerance, from home
    cid = p.connect(p.DIRECT)
    rid = p.loadURDF(str(ROBOT_URDF), useFixedBase=True, physicsClientId=cid)
    names = {p.getJointInfo(rid, j, physicsClientId=cid)[1].decode(): j for j in range(p.getNumJoints(rid, physicsClientId=cid))}
    links = {p.getJointInfo(rid, j, physicsClientId=cid)[12].decode(): j for j in range(p.getNumJoints(rid, physicsClientId=cid))}
    arm_j = [names[n] for n in ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")]
    movable = [j for j in range(p.getNumJoints(rid, physicsClientId=cid)) if p.getJointInfo(rid, j, physicsClientId=cid)[2] != p.JOINT_FIXED]
    tcp = links["hande_tcp"]
    pb_ok, pb_ts = 0, []
    for pt, R in targets:
        for j, v in zip(arm_j, home):
            p.resetJointState(rid, j, v, physicsClientId=cid)
        qx, qy, qz, qw = pin.Quaternion(R).coeffs()  # PyBullet's order: x, y, z, w
        quat = (qx, qy, qz, qw)
        t = time.perf_counter()
        sol = p.calculateInverseKinematics(rid, tcp, pt.tolist(), list(quat), maxNumIterations=200, residualThreshold=1e-5, physicsClientId=cid)
        pb_ts.append(time.perf_counter() - t)
        qs = np.array([sol[movable.index(j)] for j in arm_j])
        p2, R2 = arm.fk(qs)
        ang = np.arccos(np.clip((np.trace(R2.T @ R) - 1) / 2, -1, 1))
        pb_ok += bool(np.linalg.norm(p2 - pt) <= 1e-4 and ang <= 1e-3)
    p.disconnect(cid)
    print(f"IK: ours {ik_rate:.3f} success, {ik_ms:.3f} ms median; PyBullet {pb_ok / len(targets):.3f}, {1e3 * np.median(pb_ts):.3f} ms")
    # collision check time on collision-free configurations (the planner's common case)
    t = time.perf_counter()
    for _ in range(5):
        for q in Q:
            c.is_valid(q)
    cc_us = 1e6 * (time.perf_counter() - t) / (5 * len(Q))
    print(f"collision check: {cc_us:.1f} µs ({c.n_pairs} pairs)")
    # the task's six joint-space transits (IK seeded from the previous configuration, as the task does)
    from executive.motion import Attached
    from executive.motion.poses import GraspGeometry
    G, v = GraspGeometry(lay), spec.vessel
    c_open = CollisionChecker(lay, sash_opening=0.25)
    c_held = CollisionChecker(lay, sash_opening=0.25, vessel_W=None, finger_opening=0.020,
                              attached=Attached.vessel_in_grasp(v.radius, v.height, v.grasp_height))
    chain = [(G.pre_handle(0.0), c), (G.pre_handle(0.25), c_open), (G.pre_vessel(), c_open),
             (G.pre_vessel(lifted=True), c_held), (G.above_holder(), c_held), (G.pre_vessel(), c_open),
             (G.pre_handle(0.25), c_open), (G.pre_handle(0.0), c)]
    qs, q_prev = [], home
    for X, chk in chain:
        q_prev = solve_ik(arm, X, q_prev, checker=chk)[1]
        qs.append(q_prev)
    queries = [("home→pre_handle", c, home, qs[0]), ("pre_handle→pre_vessel", c_open, qs[1], qs[2]),
               ("pre_vessel_lifted→above_holder", c_held, qs[3], qs[4]),
               ("above_holder→pre_vessel_lifted", c_held, qs[4], qs[3]),
               ("pre_vessel→pre_handle", c_open, qs[5], qs[6]), ("pre_handle→home", c, qs[7], home)]
    firsts, totals, solved, n, straight = [], [], 0, 0, 0
    sm_ms, ratios = [], []
    cfg = SmoothingConfig()
    for name, chk, a, b in queries:
        if a is None or b is None:
            print(f"  {name}: IK failed for an end pose")
            n += args.runs
            continue
        for s in range(args.runs):
            out, path = Planner(chk, seed=s).plan(a, b)
            n += 1
            if not out.success:
                print(f"  {name} seed {s}: {out.detail}")
                continue
            solved += 1
            straight += out.metrics["straight_edge"]
            if not out.metrics["straight_edge"]:  # RRT* timings only where RRT* ran
                firsts.append(out.metrics["rrt_first_solution_s"])
                totals.append(out.metrics["plan_time_s"])
            t = time.perf_counter()
            so, tr = smooth(path, cfg, checker=chk)
            sm_ms.append(1e3 * (time.perf_counter() - t))
            _, tr_stop = smooth(path, cfg.model_copy(update={"blend": False}))
            ratios.append(tr.duration / max(tr_stop.duration, 1e-9))
        print(f"  {name}: last {out.detail}")
    res = {
        "ik_success_rate": ik_rate, "ik_median_ms": ik_ms,
        "pybullet_ik_success_rate": pb_ok / len(targets), "pybullet_ik_median_ms": 1e3 * float(np.median(pb_ts)),
        "collision_check_us": cc_us,
        "rrt_first_solution_median_ms": 1e3 * float(np.median(firsts)) if firsts else None,
        "rrt_plan_median_ms": 1e3 * float(np.median(totals)) if totals else None,
        "rrt_solved_rate": solved / n if n else 0.0,
        "straight_edge_rate": straight / n if n else 0.0, "rrt_runs": len(firsts),
        "smooth_ms_per_path": float(np.median(sm_ms)) if sm_ms else None,
        "duration_vs_stop_at_waypoints": float(np.median(ratios)) if ratios else None,
    }
    print(json.dumps(res))


if __name__ == "__main__":
    main()
