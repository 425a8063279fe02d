"""RRT* in the arm's joint space (OMPL 2.0's ``og.RRTstar``) against the coal checker.

The problem (space, bounds, validity, motion validation) is kept apart from the planner
(OMPL's demos); the :class:`~executive.motion.collision.CollisionChecker` is the only
coupling to the scene.

* Space: ``RealVectorStateSpace(6)``. Sampling box: the box spanned by start and goal,
  grown by ``cfg.sample_margin`` on every joint and cut to ``cfg.joint_bounds`` (±π by
  default, not the URDF's ±2π: every pose of this task has a solution within ±π, a 2π turn
  only winds the cables). The task's detours stay close to that box; ±π on six joints is
  ≈ 10⁴ times its volume, and uniform samples there almost never help (measured: 0.3 rad
  steps in ±π needed 40–1000+ iterations on the held-vessel transits, the box 3–100).
* Motion validation (:class:`_EdgeValidator`, Python): an edge a → b is checked at
  ``n = ⌈Σ_j r_j |Δq_j| / max_point_step⌉`` evenly spaced states, in bisection order (a
  collision in the middle is found first). ``r_j`` bounds every robot point's distance from
  joint j's axis (:meth:`CollisionChecker.lever_arms`); a point's speed is at most
  ``Σ r_j |q̇_j|``, so along the straight joint-space edge no point moves more than
  ``max_point_step`` between two checked states. This per-joint bound needs ≈ 15 % fewer
  checks than OMPL's uniform resolution with the Cauchy–Schwarz bound ``‖r‖·‖Δq‖``.
* The straight edge start → goal is tried first: when valid it is the optimum RRT*
  converges to (``metrics["straight_edge"]``).
* Budget: RRT* runs until its first exact solution or ``max_iterations``, then refines
  for ``refine_iterations`` more. Iterations, not the clock, end a run, so a seeded run is
  reproducible on any machine and under any load. ``time_limit`` is only a safety net
  against a pathological query: reaching it, at any stage, is reported as ``no_plan`` with
  the figures — never as a plan that depends on how busy the machine was. OMPL's
  RRT* only publishes its solution to the problem definition when ``solve`` returns, so
  the first solution is detected by its ``bestCost()`` becoming finite.
* Seeding, per plan: OMPL draws every RNG's seed (the sampler's, RRT*'s goal-bias coin,
  the simplifier's) from one process-wide seed generator. OMPL 2.0's ``RNG.setSeed``
  logs "already started" after the first RNG exists but does re-seed that generator
  (verified in ``tests/test_planner.py``), so ``plan`` re-seeds it with ``seed`` before
  building any OMPL object: a plan's samples depend only on its seed and inputs, not on
  what ran before in the process. (A Python ``StateSampler`` cannot be plugged in: the
  bindings expose no ``setStateSamplerAllocator``, and ``allocDefaultStateSampler`` is not
  overridable from Python.) Not thread-safe: plan from one thread.
* Only ``EXACT_SOLUTION`` counts: the status is truthy for approximate ones too.
* The solution is shortcut (``simplifyMax``, through the same validator) and re-validated
  (``PathGeometric.check``).
* The search itself (:func:`rrt_star`) also runs in an affine subspace of the joint space
  (:class:`AffineChart`, ``q = origin + B·x`` with orthonormal ``B``): its straight edges
  are straight joint edges, so the same validator and budget apply. The upright carry
  (:mod:`executive.motion.carry`) plans that way.
"""

from __future__ import annotations

import math
import time
from functools import lru_cache

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from executive.motion.collision import CollisionChecker
from executive.outcome import Outcome, Reason
from executive.task.motion import PlanningConfig

__all__ = ["AffineChart", "Planner", "path_length", "rrt_star", "seed_ompl"]

ou.setLogLevel(ou.LOG_WARN)


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's seed generator (process-wide); every OMPL RNG created afterwards draws
    its seed from it. OMPL rejects 0, hence ``+ 1``; its "already started" error is
    silenced: the re-seed is intended."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) % (2**31 - 2) + 1)
    finally:
        ou.setLogLevel(level)


def path_length(path: np.ndarray) -> float:
    """Joint-space length (rad) of a (K, 6) path."""
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0


@lru_cache(maxsize=4096)
def _bisection_order(n: int) -> np.ndarray:
    """Fractions k/n, k = 1..n, in the order an edge's states are checked: the end, then
    midpoints breadth-first (the start is valid already), shape (n,)."""
    out, queue, head = [n], [(0, n)], 0
    while head < len(queue):
        a, b = queue[head]
        head += 1
        if b - a < 2:
            continue
        m = (a + b) // 2
        out.append(m)
        queue += [(a, m), (m, b)]
    o = np.array(out, dtype=float) / n
    o.setflags(write=False)
    return o


class AffineChart:
    """Coordinates of an affine subspace of the joint space: ``q = origin + basis · x``.

    RRT* can plan in such a subspace exactly as in the joint space (:func:`rrt_star`): a
    straight edge in x is a straight joint-space edge, so the lever-arm edge check holds
    unchanged, and with orthonormal columns a distance in x is the joint-space distance, so
    ``range``, path lengths and the cost RRT* minimises keep their meaning (rad).

    Args:
        origin: a configuration on the subspace (rad, (6,)).
        basis: orthonormal columns spanning its directions, (6, d), 1 ≤ d ≤ 6.

    Raises:
        ValueError: a shape other than (6,) and (6, d), or columns that are not orthonormal.
    """

    __slots__ = ("basis", "origin")

    def __init__(self, origin: np.ndarray, basis: np.ndarray) -> None:
        o, B = np.array(origin, dtype=float), np.array(basis, dtype=float)
        if o.shape != (6,) or B.ndim != 2 or B.shape[0] != 6 or not 1 <= B.shape[1] <= 6:
            raise ValueError(f"AffineChart: origin (6,) and basis (6, d) expected, got {o.shape} and {B.shape}")
        if not np.allclose(B.T @ B, np.eye(B.shape[1]), atol=1e-12):
            raise ValueError("AffineChart: the basis columns must be orthonormal")
        o.setflags(write=False)
        B.setflags(write=False)
        self.origin, self.basis = o, B

    @property
    def dim(self) -> int:
        """d, the subspace's dimension."""
        return self.basis.shape[1]

    def to_q(self, x: np.ndarray) -> np.ndarray:
        """The configuration (rad, (6,)) at coordinates ``x`` (d,)."""
        return self.origin + self.basis @ x

    def to_x(self, q: np.ndarray) -> np.ndarray:
        """The coordinates (d,) of ``q``'s orthogonal projection onto the subspace."""
        return self.basis.T @ (np.asarray(q, dtype=float) - self.origin)


class _EdgeValidator(ob.MotionValidator):
    """OMPL motion validator: the straight joint-space edge, checked so that no robot point
    moves more than ``step`` metres between two checked states (see the module notes).
    With a ``chart``, OMPL's states are its coordinates and are mapped to joints first."""

    def __init__(self, si: ob.SpaceInformation, checker: CollisionChecker, step: float,
                 chart: AffineChart | None = None) -> None:
        super().__init__(si)
        self._valid, self._r, self._step = checker.is_valid, checker.lever_arms(), float(step)
        self._chart = chart
        self._dim = 6 if chart is None else chart.dim
        self.checks = 0  #: states checked (for the benchmark)

    def edge_valid(self, a: np.ndarray, b: np.ndarray) -> bool:
        """True when every state of a → b (rad, (6,)) is valid; ``a`` itself is not checked."""
        d = b - a
        n = max(1, math.ceil(float(self._r @ np.abs(d)) / self._step))
        valid = self._valid
        for t in _bisection_order(n):
            self.checks += 1
            if not valid(a + t * d):
                return False
        return True

    def checkMotion(self, s1, s2, *last_valid) -> bool:  # noqa: N802 - OMPL's name
        # the (s1, s2, lastValid) overload is only used by planners we do not run
        k = self._dim
        a = np.fromiter((s1[i] for i in range(k)), float, k)
        b = np.fromiter((s2[i] for i in range(k)), float, k)
        if self._chart is not None:
            a, b = self._chart.to_q(a), self._chart.to_q(b)
        return self.edge_valid(a, b)


def _out_of_time(cfg: PlanningConfig, t0: float, iterations: int, checks: int) -> tuple[Outcome, None]:
    dt = time.perf_counter() - t0
    return Outcome.fail(Reason.NO_PLAN, f"planning stopped by its wall-clock safety limit of "
                        f"{cfg.time_limit:.1f} s after {iterations} iterations ({dt:.2f} s)",
                        plan_time_s=dt, iterations=iterations, checks=checks), None


def rrt_star(checker: CollisionChecker, cfg: PlanningConfig, q_start: np.ndarray, q_goal: np.ndarray,
             low: np.ndarray, high: np.ndarray, *, seed: int,
             chart: AffineChart | None = None) -> tuple[Outcome, np.ndarray | None]:
    """The search of :meth:`Planner.plan` (module notes), in the joint space or in an affine subspace.

    The ends are not checked here: callers check them first and name what is wrong.

    Args:
        checker: the collision model.
        cfg: budget (iterations, refinement, the wall-clock safety net), range, goal bias,
            ``max_point_step``, ``simplify``.
        q_start, q_goal: the ends (rad, (6,)); with a ``chart``, both on its subspace.
        low, high: the box RRT* samples in, in the state's coordinates: joints (6,), or the
            chart's coordinates (d,); it must hold both ends.
        seed: re-seeds OMPL's seed generator before any OMPL object is built (keyword-only).
        chart: plan in ``q = chart.to_q(x)``; its states are also kept within the joints'
            position limits (the joint-space box is within them by construction).

    Returns:
        ``(Outcome, path (K, 6))`` with the exact ends, or ``(no_plan, None)``; the metrics
        of :meth:`Planner.plan`.
    """
    t0 = time.perf_counter()
    qs, qg = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
    k = 6 if chart is None else chart.dim
    xs, xg = (qs, qg) if chart is None else (chart.to_x(qs), chart.to_x(qg))
    seed_ompl(seed)
    space = ob.RealVectorStateSpace(k)
    bounds = ob.RealVectorBounds(k)
    for i in range(k):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    is_valid = checker.is_valid
    buf = np.empty(k)
    if chart is None:
        def valid(state) -> bool:
            for i in range(k):
                buf[i] = state[i]
            return is_valid(buf)
    else:
        to_q, lim_lo, lim_hi = chart.to_q, checker.model.lowerPositionLimit, checker.model.upperPositionLimit

        def valid(state) -> bool:
            for i in range(k):
                buf[i] = state[i]
            q = to_q(buf)
            return bool(np.all(q >= lim_lo) and np.all(q <= lim_hi)) and is_valid(q)

    si.setStateValidityChecker(valid)
    mv = _EdgeValidator(si, checker, cfg.max_point_step, chart)
    si.setMotionValidator(mv)
    si.setup()
    if mv.edge_valid(qs, qg):  # the straight edge is valid: it is also the shortest path
        out = np.array([qs, qg])
        dt = time.perf_counter() - t0
        return Outcome.ok(f"direct edge, {path_length(out):.2f} rad", plan_time_s=dt, first_solution_s=dt,
                          straight_edge=1, iterations=0, first_iterations=0, checks=mv.checks,
                          path_length_rad=path_length(out), waypoints=2), out
    start, goal = space.allocState(), space.allocState()
    for i in range(k):
        start[i], goal[i] = float(xs[i]), float(xg[i])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal, 1e-6)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    rrt = og.RRTstar(si)
    rrt.setRange(cfg.range)
    rrt.setGoalBias(cfg.goal_bias)
    rrt.setProblemDefinition(pdef)
    rrt.setup()
    deadline = t0 + cfg.time_limit
    n_max = cfg.max_iterations

    def stop_first() -> bool:
        # RRT* adds its solution to pdef only on return: a finite best cost is the first one
        return (math.isfinite(rrt.bestCost().value()) or rrt.numIterations() >= n_max
                or time.perf_counter() > deadline)

    t_rrt = time.perf_counter()
    status = rrt.solve(ob.PlannerTerminationCondition(stop_first))
    t_first = time.perf_counter() - t0
    t_rrt_first = time.perf_counter() - t_rrt
    iters_first = rrt.numIterations()
    exact = status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    if time.perf_counter() > deadline:
        return _out_of_time(cfg, t0, rrt.numIterations(), mv.checks)
    if not exact:
        kind = status.getStatus().name.lower()
        return Outcome.fail(Reason.NO_PLAN, f"no exact solution in {iters_first} iterations / {t_first:.2f} s "
                            f"(planner: {kind})", plan_time_s=t_first, iterations=iters_first,
                            checks=mv.checks), None
    if cfg.refine_iterations > 0:
        n_ref = iters_first + cfg.refine_iterations

        def stop_refine() -> bool:
            return rrt.numIterations() >= n_ref or time.perf_counter() > deadline

        status = rrt.solve(ob.PlannerTerminationCondition(stop_refine))
        if time.perf_counter() > deadline:
            return _out_of_time(cfg, t0, rrt.numIterations(), mv.checks)
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:  # pragma: no cover - RRT* keeps its best
            return Outcome.fail(Reason.NO_PLAN, "refinement lost the exact solution",
                                plan_time_s=time.perf_counter() - t0), None
    path = pdef.getSolutionPath()
    if cfg.simplify:
        og.PathSimplifier(si).simplifyMax(path)
    if not path.check():
        return Outcome.fail(Reason.NO_PLAN, "the simplified path failed re-validation",
                            plan_time_s=time.perf_counter() - t0, iterations=rrt.numIterations()), None
    out = np.array([[s[i] for i in range(k)] for s in path.getStates()])
    if chart is not None:
        out = out @ chart.basis.T + chart.origin
    out[0], out[-1] = qs, qg
    dt = time.perf_counter() - t0
    L = path_length(out)
    return Outcome.ok(f"{len(out)} waypoints, {L:.2f} rad in {dt * 1000:.0f} ms "
                      f"(first solution after {iters_first} iterations, {t_first * 1000:.0f} ms)",
                      plan_time_s=dt, first_solution_s=t_first, rrt_first_solution_s=t_rrt_first, straight_edge=0,
                      iterations=rrt.numIterations(), first_iterations=iters_first, checks=mv.checks,
                      path_length_rad=L, waypoints=len(out)), out


class Planner:
    """Collision-free joint paths between two configurations.

    Args:
        checker: the collision model of the scene state the motion happens in.
        cfg: budget, bounds and resolution.
        seed: seeds OMPL's RNGs (keyword-only). Re-applied at the start of every ``plan``,
            so a query's result does not depend on the queries before it in the process.
    """

    def __init__(self, checker: CollisionChecker, cfg: PlanningConfig = PlanningConfig(), *, seed: int = 0) -> None:
        self.checker, self.cfg, self.seed = checker, cfg, int(seed)
        m = checker.model
        self.limits_lo, self.limits_hi = m.lowerPositionLimit.copy(), m.upperPositionLimit.copy()

    def violations(self, q: np.ndarray) -> str | None:
        """What is wrong with ``q`` (rad, (6,)) as an end of a plan (a joint beyond its limit, a
        colliding pair), or ``None``."""
        for i, v in enumerate(q):
            if not self.limits_lo[i] <= v <= self.limits_hi[i]:
                return f"joint {i} at {v:.3f} rad is beyond its limit ±{self.limits_hi[i]:.3f} rad"
        hit = self.checker.first_collision(q)
        return f"in collision: {hit}" if hit else None

    def sampling_box(self, qs: np.ndarray, qg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) (rad, (6,)) of the box RRT* samples in: start and goal's box grown by
        ``sample_margin``, within ``joint_bounds`` (widened to hold start and goal)."""
        b = np.asarray(self.cfg.joint_bounds)
        m = self.cfg.sample_margin
        lo = np.maximum(np.minimum(qs, qg) - m, np.minimum(-b, np.minimum(qs, qg)))
        hi = np.minimum(np.maximum(qs, qg) + m, np.maximum(b, np.maximum(qs, qg)))
        return lo, hi

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> tuple[Outcome, np.ndarray | None]:
        """A collision-free path from ``q_start`` to ``q_goal`` (rad, (6,)).

        Returns:
            ``(Outcome, path (K, 6))`` with the exact start and goal as its ends, or
            ``(Outcome, None)``: ``invalid_start`` / ``invalid_goal`` (detail: what collides
            or which limit), ``no_plan`` (no exact solution within the budget). Metrics:
            ``plan_time_s``, ``first_solution_s`` (RRT*'s first exact solution, or the
            straight edge's check), ``rrt_first_solution_s`` (from RRT*'s start, when it ran),
            ``straight_edge`` (1 when the direct edge was valid),
            ``iterations``, ``first_iterations``, ``checks`` (states checked),
            ``path_length_rad``, ``waypoints``.
        """
        qs, qg = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
        why = self.violations(qs)
        if why:
            return Outcome.fail(Reason.INVALID_START, f"start {why}"), None
        why = self.violations(qg)
        if why:
            return Outcome.fail(Reason.INVALID_GOAL, f"goal {why}"), None
        lo, hi = self.sampling_box(qs, qg)
        return rrt_star(self.checker, self.cfg, qs, qg, lo, hi, seed=self.seed)
