"""RRT* in the arm's joint space (OMPL 2.0's ``og.RRTstar``) against the coal checker.

The problem (space, bounds, validity, resolution) is kept apart from the planner (OMPL's
demos); the :class:`~executive.motion.collision.CollisionChecker` is the only coupling to
the scene.

* Space: ``RealVectorStateSpace(6)``. Bounds: ``cfg.joint_bounds`` (±π by default, not the
  URDF's ±2π: every pose of this task has a solution within ±π on each joint, a 2π turn of
  a joint only winds the cables, and the space is 2⁵ times smaller). A start or goal outside
  them, but within the joint limits, widens that joint's bounds to include it.
* Motion validation: OMPL checks states along each edge every
  ``max_point_step / ‖r‖`` radians (Euclidean), where ``r_j`` bounds the distance of any
  robot point from joint j: by Cauchy–Schwarz no point of the robot moves more than
  ``max_point_step`` (3 mm, half the sash glass) between two checked states.
* Budget: RRT* runs until its first exact solution or ``max_iterations``, then refines for
  ``refine_iterations`` more; ``time_limit`` is only a safety ceiling. Iterations, not the
  clock, end a normal run, so a seeded run is reproducible on any machine.
* The straight edge start → goal is tried first: when valid it is the optimum RRT* converges to.
* Seeding: OMPL's RNG seed generator takes a seed once per process, before any sampling; a
  process's sequence of queries is reproducible from the first planner's seed.
* Only ``EXACT_SOLUTION`` counts: the status is truthy for approximate ones too.
* The solution is shortcut (``simplifyMax``) and re-validated (``PathGeometric.check``).
"""

from __future__ import annotations

import math
import time

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from executive.motion.collision import CollisionChecker
from executive.motion.config import PlanningConfig
from executive.outcome import Outcome, Reason

__all__ = ["Planner", "path_length"]

ou.setLogLevel(ou.LOG_WARN)
_OMPL_SEED: list[int] = []  # OMPL's seed generator can be seeded once per process, before any RNG exists


def _seed_ompl(seed: int) -> None:
    """Seed OMPL's RNG (process-wide). OMPL ignores a later seed once sampling started: a
    process's sequence of queries is then reproducible from the first seed."""
    if not _OMPL_SEED:
        ou.RNG.setSeed(seed + 1)  # OMPL rejects 0
        _OMPL_SEED.append(seed)


def path_length(path: np.ndarray) -> float:
    """Joint-space length (rad) of a (K, 6) path."""
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0


class Planner:
    """Collision-free joint paths between two configurations.

    Args:
        checker: the collision model of the scene state the motion happens in.
        cfg: budget, bounds and resolution.
        seed: OMPL's RNG seed (keyword-only; reset before each query, so a query's result
            does not depend on the queries before it).
    """

    def __init__(self, checker: CollisionChecker, cfg: PlanningConfig = PlanningConfig(), *, seed: int = 0) -> None:
        self.checker, self.cfg, self.seed = checker, cfg, int(seed)
        m = checker.model
        self.limits_lo, self.limits_hi = m.lowerPositionLimit.copy(), m.upperPositionLimit.copy()
        self.resolution = cfg.max_point_step / checker.point_bound()  #: rad between checked states

    def _violations(self, q: np.ndarray) -> str | None:
        for i, v in enumerate(q):
            if not self.limits_lo[i] <= v <= self.limits_hi[i]:
                return f"joint {i} at {v:.3f} rad is beyond its limit ±{self.limits_hi[i]:.3f} rad"
        hit = self.checker.first_collision(q)
        return f"in collision: {hit}" if hit else None

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> tuple[Outcome, np.ndarray | None]:
        """A collision-free path from ``q_start`` to ``q_goal`` (rad, (6,)).

        Returns:
            ``(Outcome, path (K, 6))`` with the exact start and goal as its ends, or
            ``(Outcome, None)``: ``invalid_start`` / ``invalid_goal`` (detail: what collides
            or which limit), ``no_plan`` (no exact solution within the budget). Metrics:
            ``plan_time_s``, ``first_solution_s``, ``iterations``, ``path_length_rad``,
            ``waypoints``.
        """
        cfg = self.cfg
        qs, qg = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
        why = self._violations(qs)
        if why:
            return Outcome.fail(Reason.INVALID_START, f"start {why}"), None
        why = self._violations(qg)
        if why:
            return Outcome.fail(Reason.INVALID_GOAL, f"goal {why}"), None
        t0 = time.perf_counter()
        _seed_ompl(self.seed)
        space = ob.RealVectorStateSpace(6)
        bounds = ob.RealVectorBounds(6)
        for i, b in enumerate(cfg.joint_bounds):
            lo = min(-b, qs[i], qg[i])
            hi = max(b, qs[i], qg[i])
            bounds.setLow(i, lo)
            bounds.setHigh(i, hi)
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        is_valid = self.checker.is_valid
        buf = np.empty(6)

        def valid(state) -> bool:
            for i in range(6):
                buf[i] = state[i]
            return is_valid(buf)

        si.setStateValidityChecker(valid)
        si.setStateValidityCheckingResolution(self.resolution / space.getMaximumExtent())
        si.setup()
        start, goal = space.allocState(), space.allocState()
        for i in range(6):
            start[i], goal[i] = float(qs[i]), float(qg[i])
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(start, goal, 1e-6)
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        if si.checkMotion(start, goal):  # the straight edge is valid: it is also the shortest path
            out = np.array([qs, qg])
            dt = time.perf_counter() - t0
            return Outcome.ok(f"direct edge, {path_length(out):.2f} rad", plan_time_s=dt, first_solution_s=dt,
                              iterations=0, path_length_rad=path_length(out), waypoints=2), out
        rrt = og.RRTstar(si)
        rrt.setRange(cfg.range)
        rrt.setGoalBias(cfg.goal_bias)
        rrt.setProblemDefinition(pdef)
        rrt.setup()
        deadline = t0 + cfg.time_limit
        n_max = cfg.max_iterations

        def stop_first() -> bool:
            return pdef.hasExactSolution() or rrt.numIterations() >= n_max or time.perf_counter() > deadline

        status = rrt.solve(ob.PlannerTerminationCondition(stop_first))
        t_first = time.perf_counter() - t0
        iters_first = rrt.numIterations()
        exact = status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
        if not exact:
            kind = status.getStatus().name.lower()
            return Outcome.fail(Reason.NO_PLAN, f"no exact solution in {iters_first} iterations / {t_first:.2f} s "
                                f"(planner: {kind})", plan_time_s=t_first, iterations=iters_first), None
        if cfg.refine_iterations > 0:
            n_ref = iters_first + cfg.refine_iterations

            def stop_refine() -> bool:
                return rrt.numIterations() >= n_ref or time.perf_counter() > deadline

            rrt.solve(ob.PlannerTerminationCondition(stop_refine))
        path = pdef.getSolutionPath()
        if cfg.simplify:
            og.PathSimplifier(si).simplifyMax(path)
        if not path.check():
            return Outcome.fail(Reason.NO_PLAN, "the simplified path failed re-validation",
                                plan_time_s=time.perf_counter() - t0, iterations=rrt.numIterations()), None
        states = path.getStates()
        out = np.array([[s[i] for i in range(6)] for s in states])
        out[0], out[-1] = qs, qg
        dt = time.perf_counter() - t0
        L = path_length(out)
        return Outcome.ok(f"{len(out)} waypoints, {L:.2f} rad in {dt * 1000:.0f} ms",
                          plan_time_s=dt, first_solution_s=t_first, iterations=rrt.numIterations(),
                          path_length_rad=L, waypoints=len(out)), out
