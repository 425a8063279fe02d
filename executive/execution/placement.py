"""Setting the vessel down: position-only (the paper's), guarded by the wrist F/T sensor, or with a spiral search.

Strategies (the task's ``placement.strategy``):

* ``position`` — the paper's: lower along a line to just above the support and release.
* ``guarded`` — descend slowly until the wrist F/T sensor (:mod:`executive.sim.ft`, tared
  first, as UR's ``zero_ftsensor()`` before a force task) reads the support taking the
  vessel's weight. Seated (the bottom within ``seat_tolerance`` of the support): release.
  Stopped above it (the socket's rim): fail at once with ``holder_collision`` — never push
  through.
* ``search`` — guarded, and on the rim: lift 1 mm, then search for the socket in an
  Archimedean spiral around the nominal centre while pressing down lightly (an admittance on
  the vertical: the TCP rises when the sensed force exceeds the target, sinks when it is
  less). When the vessel drops over the rim into the socket, a guarded descent seats it; if
  that stops above the floor (the vessel went in at the socket's edge, tilted in the fingers
  by the drag over the rim), it is eased in (:class:`Comply`): pressed lightly with the TCP
  free to slide where the wall pushes it.
  This is the classic peg-in-hole spiral search (Chhatpar & Branicky, "Search strategies for
  peg-in-hole assemblies with position uncertainty", IROS 2001; the spiral search of UR's
  force-mode examples): the spiral's pitch is below twice the radial clearance, so some
  turn passes within the clearance of the socket's axis.

Every force-guided move is a :class:`~executive.control.loop.LiveReference`: its TCP target
moves a little each cycle and is followed by a few Newton steps of the DLS IK; the limits
(glass force, grip, spill) stay on the whole time.

What the placement decides on is the robot's own: the F/T sensor, and where its kinematics and
its in-hand look put the vessel's bottom (:meth:`~executive.execution.episode.Episode.held_vessel_bottom`)
against where it believes the support is. The payload the sensor compensates is the map's
vessel at the centre of mass the in-hand look gives. Even the paper's ``position`` strategy
stops on the sensor when the vessel meets the rim (:class:`RimStop`): a contact above the
believed socket floor is a rim, not a seat.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from executive.control.loop import LiveReference
from executive.motion.ik import track_pose
from executive.outcome import Outcome, Reason

__all__ = ["PlacementTuning", "ForceWindow", "Descent", "Spiral", "Comply", "RimStop", "position_set_down",
           "guarded_set_down", "search_set_down"]


@dataclass(frozen=True, slots=True)
class PlacementTuning:
    """Force-guided set-down settings (SI units).

    Attributes:
        descent_speed: guarded speed where a contact may come (m/s): slow, so the contact is caught within a
            fraction of a millimetre (20 ms of sensing is 0.2 mm at 1 cm/s).
        slow_band: the guarded speed holds within this of each possible contact height (m).
        contact_force: the support's vertical force on the held vessel that counts as contact (N):
            5σ above the sensor's noise averaged over ``window`` samples (σ 1.75 N / √10 ≈ 0.55 N).
        window: sensor samples averaged (500 Hz: 10 samples = 20 ms).
        max_depth: how far below the nominal seat a descent may go before giving up (m).
        push_force: the light downward force held during the spiral search (N).
        admittance: vertical speed per newton of force error during the search (m/s/N).
        spiral_speed: the spiral's speed along its path (m/s).
        spiral_radius: the largest offset searched (m): the grasp-in-hand and docking errors.
        drop: a fall of the vessel's bottom by this much during the search means it entered the socket (m).
        lateral_admittance: horizontal speed per newton of sensed lateral force while the vessel is eased into
            the socket after the search (m/s/N).
        lateral_deadband: lateral force below which the TCP does not slide (N): twice the window's noise.
        comply_margin: easing in lasts as long as the admittance takes to lower the vessel from where it stopped,
            pressing at ``push_force`` where nothing holds it, and this much more (s); a vessel still above the
            floor then is wedged.
    """

    descent_speed: float = 0.01
    slow_band: float = 0.003
    contact_force: float = 3.0
    window: int = 10
    max_depth: float = 0.004
    push_force: float = 4.0
    admittance: float = 0.002
    spiral_speed: float = 0.004
    spiral_radius: float = 0.006
    drop: float = 0.003
    lateral_admittance: float = 0.002
    lateral_deadband: float = 1.0
    comply_margin: float = 1.0


class ForceWindow:
    """The mean (world) force on the tool over the last sensor samples (N): vertical, and horizontal."""

    def __init__(self, ep, window: int) -> None:
        self.ep = ep
        self.samples: deque[np.ndarray] = deque(maxlen=window)
        self._seen = -1

    def _update(self) -> None:
        ft = self.ep.robot.ft
        f = self.ep.ft_force_world()  # read every cycle: a new sample every 2 ms (500 Hz), held in between
        if ft.samples != self._seen:
            self.samples.append(f)
            self._seen = ft.samples

    def value(self) -> float:
        """The mean vertical force (N, up positive: the support pushing up on the held vessel)."""
        self._update()
        return sum(float(f[2]) for f in self.samples) / len(self.samples)

    def carrying(self, threshold: float) -> float | None:
        """The mean vertical force (N) once a full window of samples exceeds ``threshold``: the support has taken
        the vessel (``None``: not yet)."""
        f = self.value()
        return f if len(self.samples) == self.samples.maxlen and f > threshold else None

    def lateral(self) -> np.ndarray:
        """The mean horizontal force (N, world x, y): a socket's wall pushing the held vessel towards its axis."""
        self._update()
        return np.mean([f[:2] for f in self.samples], axis=0)


class _TCPReference(LiveReference):
    """A live reference following a TCP target computed each cycle (``target(k) -> (4, 4)``)."""

    def __init__(self, ep, cycles: int) -> None:
        super().__init__(ep.dt, cycles)
        self.ep = ep
        self.q_prev = ep.q_hold.copy()
        self.X0 = np.eye(4)
        p, R = ep.kin.fk(ep.q_hold)
        self.X0[:3, :3], self.X0[:3, 3] = R, p

    def target(self, k: int) -> np.ndarray:
        raise NotImplementedError

    def advance(self, k: int) -> None:
        q = track_pose(self.ep.kin, self.q_prev, self.target(k), cfg=self.ep.task.planning.ik)
        self.qd[k] = (q - self.q_prev) / self.dt
        self.q[k] = q
        self.q_prev = q


class Descent(_TCPReference):
    """Straight down from the current pose: fast in free space, slow where a contact may come.

    ``slow_bands`` are heights of the TCP's descent (m, downwards from the start) between which
    a contact is possible (around the socket's rim, just above the floor): there it moves at
    ``slow``, elsewhere at ``fast``, never changing speed faster than ``acceleration`` — it
    slows down before a band so as to enter it at ``slow``. At most ``depth`` metres.
    """

    def __init__(self, ep, *, depth: float, fast: float, slow: float, acceleration: float,
                 slow_bands: tuple[tuple[float, float], ...]) -> None:
        worst = depth / slow + 2 * fast / acceleration
        super().__init__(ep, int(worst / ep.dt) + 1)
        self.depth, self.fast, self.slow, self.acc = depth, fast, slow, acceleration
        self.bands = tuple(sorted(slow_bands))
        self.s = self.v = 0.0

    def _speed_limit(self, s: float) -> float:
        limit = self.fast
        for lo, hi in self.bands:
            if lo <= s <= hi:
                return self.slow
            if s < lo:  # ahead: arrive at the band at the slow speed
                limit = min(limit, math.sqrt(self.slow ** 2 + 2 * self.acc * (lo - s)))
        return limit

    def target(self, k: int) -> np.ndarray:
        dv = self.acc * self.dt
        self.v = min(self.v + dv, self._speed_limit(self.s)) if self.s < self.depth else max(self.v - dv, 0.0)
        self.s = min(self.s + self.v * self.dt, self.depth)
        X = self.X0.copy()
        X[2, 3] -= self.s
        return X


class Spiral(_TCPReference):
    """An Archimedean spiral about the start (pitch ``pitch`` m per turn) at ``speed`` m/s, the height by admittance."""

    def __init__(self, ep, force: ForceWindow, tuning: PlacementTuning, *, pitch: float) -> None:
        b = pitch / (2 * math.pi)
        turns_length = math.pi * tuning.spiral_radius ** 2 / pitch  # ≈ length of a spiral out to the radius
        super().__init__(ep, int(turns_length / tuning.spiral_speed / ep.dt) + 1)
        self.b, self.force, self.tuning = b, force, tuning
        self.theta = 0.0
        self.z = 0.0

    def target(self, k: int) -> np.ndarray:
        tu, dt = self.tuning, self.dt
        r = max(self.b * self.theta, 1e-4)
        self.theta += tu.spiral_speed * dt / r  # constant speed along the path: dθ = v·dt / r
        f_up = self.force.value()  # the support pushes up on the vessel; target: push_force
        self.z += tu.admittance * (f_up - tu.push_force) * dt
        X = self.X0.copy()
        X[0, 3] += self.b * self.theta * math.cos(self.theta)
        X[1, 3] += self.b * self.theta * math.sin(self.theta)
        X[2, 3] += self.z
        return X


class Comply(_TCPReference):
    """The vessel eased into the socket: pressing down lightly (the height by admittance, as :class:`Spiral`) with
    the TCP free to slide where the socket's wall pushes the vessel (the horizontal position by admittance on the
    sensed lateral force beyond ``lateral_deadband``, at most ``spiral_radius`` from the start).

    The active counterpart of a remote-centre compliance: a vessel that went in at the socket's edge, tilted in
    the fingers, is pushed by the wall towards the axis and slides down instead of wedging.
    """

    def __init__(self, ep, force: ForceWindow, tuning: PlacementTuning, seconds: float) -> None:
        super().__init__(ep, int(seconds / ep.dt) + 1)
        self.force, self.tuning = force, tuning
        self.xy = np.zeros(2)
        self.z = 0.0

    def target(self, k: int) -> np.ndarray:
        tu, dt = self.tuning, self.dt
        self.z += tu.admittance * (self.force.value() - tu.push_force) * dt
        f = self.force.lateral()
        mag = float(np.hypot(f[0], f[1]))
        if mag > tu.lateral_deadband:
            self.xy += tu.lateral_admittance * (1.0 - tu.lateral_deadband / mag) * f * dt
            r = float(np.hypot(self.xy[0], self.xy[1]))
            if r > tu.spiral_radius:
                self.xy *= tu.spiral_radius / r
        X = self.X0.copy()
        X[:2, 3] += self.xy
        X[2, 3] += self.z
        return X


def _know_payload(ep) -> None:
    """Tell the sensor the held vessel's mass (the map's) and where its centre of mass sits (the in-hand look's)."""
    m, c = ep.believed_payload()
    ep.robot.ft.set_payload(m, (float(c[0]), float(c[1]), float(c[2])))


def _zero_sensor(ep, *, check=None, expect=(), seconds: float = 0.1) -> Outcome:
    """Hold still for ``seconds`` and zero the sensor on the mean of that window: UR's ``zero_ftsensor()``
    before a force task. One sample would leave its own noise (σ 1.75 N) as an offset; 50 leave 0.25 N."""
    _know_payload(ep)
    window: list[np.ndarray] = []

    def collect(e, s) -> Outcome | None:
        window.append(e.robot.ft.read_raw_compensated().copy())
        return check(e, s) if check is not None else None

    out = ep.hold(seconds, check=collect, expect=expect)
    if out.success:
        ep.robot.ft.tare(np.mean(window, axis=0))
    return out


def _bottom_above(ep, support_W: np.ndarray) -> float:
    """How far the robot believes the held vessel's bottom stands above the (believed) support (m)."""
    return float(ep.held_vessel_bottom()[2] - support_W[2])


class RimStop:
    """The ``position`` strategy's rim check: the F/T sensor feels the vessel meet something while the robot
    believes it still above the socket floor — the rim — and the lowering stops (``holder_collision``).

    The reference is ``zero`` (N; :func:`position_set_down` tares the sensor first, so 0), else the
    reading as the lowering starts (its first 20 ms): the vertical force rising past ``contact_force``
    over the mean of the last 20 ms is a contact.

    Args:
        seat_W: the believed socket floor. contact_force: N. above: a contact felt with the bottom believed
            more than this above the floor is the rim (m). window: samples averaged. zero: the reference (N).
    """

    def __init__(self, seat_W: np.ndarray, *, contact_force: float, above: float, window: int = 10,
                 zero: float | None = None) -> None:
        self.seat_W, self.contact_force, self.above = np.asarray(seat_W, float), contact_force, above
        self.samples: deque[float] = deque(maxlen=window)
        self.zero: float | None = zero
        self._seen = -1

    def check(self, then=None):
        """The per-cycle check (``then`` runs first: the grasp must hold)."""
        def fn(ep, s) -> Outcome | None:
            if then is not None and (trip := then(ep, s)) is not None:
                return trip
            ft = ep.robot.ft
            f = float(ep.ft_force_world()[2])
            if ft.samples != self._seen:
                self._seen = ft.samples
                self.samples.append(f)
            if len(self.samples) < self.samples.maxlen:
                return None
            mean = sum(self.samples) / len(self.samples)
            if self.zero is None:
                self.zero = mean
                return None
            rise = mean - self.zero
            height = _bottom_above(ep, self.seat_W)
            if rise > self.contact_force and height > self.above:
                return Outcome.fail(Reason.HOLDER_COLLISION, f"the vessel met the holder's rim: F/T {rise:.1f} N "
                                    f"with its bottom {height * 1e3:.1f} mm above the socket floor (believed), "
                                    f"at t = {s.t:.2f} s", force_n=rise, height_m=height)
            return None
        return fn


def position_set_down(ep, X_goal: np.ndarray, seat_W: np.ndarray, *, contact_force: float, above: float,
                      check=None, expect=()) -> Outcome:
    """The paper's position-only set-down: a straight line to ``X_goal``, stopped by the rim check
    (:class:`RimStop`). The sensor is zeroed first, over 0.1 s still: the line's first 20 ms alone
    left their own noise (σ 0.55 N) in the reference, and a 3 N threshold then met a noise peak
    during a long descent (a false rim 10 mm above it).
    """
    zeroed = _zero_sensor(ep, check=check, expect=expect)
    if not zeroed.success:
        return zeroed
    rim = RimStop(seat_W, contact_force=contact_force, above=above, zero=0.0)
    return ep.line(X_goal, check=rim.check(check), collision_check=False, expect=expect)


def guarded_descent(ep, support_W: np.ndarray, tuning: PlacementTuning, *, contact_heights: tuple[float, ...] = (),
                    check=None, expect=()) -> tuple[Outcome, float]:
    """Descend until the support takes the vessel (F/T contact) or ``max_depth`` below the seat.

    ``contact_heights``: heights of the vessel's bottom above the support (m) where it may meet
    something on the way (the socket's rim); the descent is slow near them and near the support.

    Returns ``(outcome, height of the vessel's bottom above the support at the stop, m)``;
    the outcome is OK at a contact, else the motion's failure or ``holder_collision`` when
    no contact came.
    """
    zeroed = _zero_sensor(ep, check=check, expect=expect)
    if not zeroed.success:
        return zeroed, _bottom_above(ep, support_W)
    force = ForceWindow(ep, tuning.window)
    start = _bottom_above(ep, support_W)
    depth = start + tuning.max_depth
    band = tuning.slow_band
    bands = tuple((max(start - h - band, 0.0), start - h + band) for h in (*contact_heights, 0.0) if h < start)

    def contact(e, s) -> Outcome | None:
        if check is not None and (trip := check(e, s)) is not None:
            return trip
        if (f := force.carrying(tuning.contact_force)) is not None:
            return Outcome.ok(f"contact {f:.1f} N", contact_force_n=f)
        return None

    c = ep.task.cartesian
    descent = Descent(ep, depth=max(depth, 1e-3), fast=c.speed, slow=tuning.descent_speed,
                      acceleration=c.acceleration, slow_bands=bands)
    out = ep.execute(descent, check=contact, expect=expect)
    height = _bottom_above(ep, support_W)
    if out.success and "contact_force_n" not in out.metrics:
        return Outcome.fail(Reason.HOLDER_COLLISION, f"no contact within {depth * 1e3:.1f} mm of descent "
                            f"(bottom {height * 1e3:.1f} mm above the support)"), height
    return out, height


def guarded_set_down(ep, support_W: np.ndarray, tuning: PlacementTuning, *, seat_tolerance: float,
                     contact_heights: tuple[float, ...] = (), check=None, expect=()) -> Outcome:
    """``guarded``: descend to contact; seated → OK (the caller releases); on the rim → holder_collision."""
    out, height = guarded_descent(ep, support_W, tuning, contact_heights=contact_heights, check=check, expect=expect)
    if not out.success:
        return out
    f = out.metrics["contact_force_n"]
    if height > seat_tolerance:
        return Outcome.fail(Reason.HOLDER_COLLISION, f"guarded descent stopped {height * 1e3:.1f} mm above the "
                            f"socket floor on a {f:.1f} N contact (the rim): not pushing through", force_n=f,
                            height_m=height)
    return Outcome.ok(f"set down on a {f:.1f} N contact, {height * 1e3:.2f} mm above the support", contact_force_n=f,
                      height_m=height)


def search_set_down(ep, support_W: np.ndarray, tuning: PlacementTuning, *, seat_tolerance: float, clearance: float,
                    contact_heights: tuple[float, ...] = (), check=None, expect=()) -> Outcome:
    """``search``: guarded; on the rim, lift 1 mm and spiral under a light force until the vessel drops in, then seat."""
    out, height = guarded_descent(ep, support_W, tuning, contact_heights=contact_heights, check=check, expect=expect)
    if not out.success:
        return out
    if height <= seat_tolerance:
        f = out.metrics["contact_force_n"]
        return Outcome.ok(f"set down on a {f:.1f} N contact at the first descent", contact_force_n=f, spiral_s=0.0)
    X = ep.kin.fk(ep.q_hold)
    up = np.eye(4)
    up[:3, :3], up[:3, 3] = X[1], X[0] + np.array([0.0, 0.0, 0.001])
    lift = ep.line(up, check=check, collision_check=False, expect=expect)
    if not lift.success:
        return lift
    force = ForceWindow(ep, tuning.window)
    z_rim = height
    pitch = 1.6 * clearance  # < 2 × clearance: a turn passes within the clearance of the socket's axis

    def dropped(e, s) -> Outcome | None:
        if check is not None and (trip := check(e, s)) is not None:
            return trip
        h = _bottom_above(e, support_W)
        if h < z_rim - tuning.drop:
            return Outcome.ok(f"dropped into the socket {h * 1e3:.1f} mm above its floor", height_m=h)
        return None

    t0 = ep.robot.time()
    zeroed = _zero_sensor(ep, check=check, expect=expect)
    if not zeroed.success:
        return zeroed
    out = ep.execute(Spiral(ep, force, tuning, pitch=pitch), check=dropped, expect=expect)
    spiral_s = ep.robot.time() - t0
    if not out.success:
        return out
    if "height_m" not in out.metrics:
        return Outcome.fail(Reason.HOLDER_COLLISION, f"spiral search out to {tuning.spiral_radius * 1e3:.0f} mm found "
                            f"no socket in {spiral_s:.1f} s (bottom {_bottom_above(ep, support_W) * 1e3:.1f} mm "
                            f"above the socket floor)", spiral_s=spiral_s)
    out, height = guarded_descent(ep, support_W, tuning, check=check, expect=expect)
    if not out.success:
        return out
    eased = 0.0
    if height > seat_tolerance:  # in at the edge and stopped: ease it in, free to slide where the wall pushes it
        stopped, force = height, ForceWindow(ep, tuning.window)

        def seated(e, s) -> Outcome | None:
            if check is not None and (trip := check(e, s)) is not None:
                return trip
            f = force.carrying(tuning.contact_force)  # read every cycle: the window stays current
            if f is not None and _bottom_above(e, support_W) <= seat_tolerance:  # down, and the floor carries it
                return Outcome.ok("seated", contact_force_n=f)
            return None

        t1 = ep.robot.time()
        seconds = stopped / (tuning.admittance * tuning.push_force) + tuning.comply_margin
        out = ep.execute(Comply(ep, force, tuning, seconds), check=seated, expect=expect)
        eased = ep.robot.time() - t1
        if not out.success:
            return out
        height = _bottom_above(ep, support_W)
        if "contact_force_n" not in out.metrics:
            return Outcome.fail(Reason.HOLDER_COLLISION, f"after the search the vessel stopped {stopped * 1e3:.1f} mm "
                                f"above the socket floor, and {eased:.1f} s of easing it in left it "
                                f"{height * 1e3:.1f} mm above: wedged", height_m=height, spiral_s=spiral_s,
                                eased_s=eased)
    eased_in = f", eased in for {eased:.1f} s" if eased else ""
    return Outcome.ok(f"found the socket in {spiral_s:.1f} s of spiral search{eased_in} and set down on a "
                      f"{out.metrics['contact_force_n']:.1f} N contact", spiral_s=spiral_s, eased_s=eased,
                      contact_force_n=out.metrics["contact_force_n"])
