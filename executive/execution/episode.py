"""One run of a task: the simulated cell, the robot on it, what it believes, and the primitives steps use.

An :class:`Episode` is the context the state machine's leaves receive. It keeps three kinds
of knowledge apart:

* the **world** (:class:`~executive.sim.world.World`, built from the task's world:
  :meth:`~executive.task.spec.TaskSpec.world`) — read only by the judges (:attr:`judge`,
  :attr:`monitor`) and the video recorder;
* the **robot** (:attr:`robot`, an :class:`~executive.interface.RobotInterface`): its encoders,
  wrist F/T sensor, camera and gripper, the only things a decision may read;
* the **belief** (:attr:`belief`): the map (the task's ``scene`` as written) corrected by
  what the robot sensed; the planner, IK, the grasp candidates and the goal poses are built
  from it (:attr:`layout`, :attr:`kin`, :attr:`geometry`).

It owns the plant mismatch, the controller and its model and the one control loop
(:class:`~executive.control.loop.ControlLoop`) with its log, and offers the motions a step is
built from (:mod:`executive.execution.motions`: transit, line, carry, gripper, hold) — each
returns an :class:`~executive.outcome.Outcome`, never raises for an expected failure.

Every control cycle of every motion runs the judges' monitors (and the motion's own check,
such as the handle force while the sash is lifted), and in a free motion the robot's own
contact stop (:mod:`executive.execution.contact`); a trip ends the motion with its reason.

Randomness: one seed, from which independent streams are spawned
(:class:`Streams`, ``numpy.random.SeedSequence.spawn``), one per consumer — IK restarts,
the planner, the encoders' noise, the F/T sensor, the camera, perception's RANSAC — so that
changing a planning setting never changes the noise sequence, and each consumer stays
reproducible on its own.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from executive.control import from_spec
from executive.control.base import Controller
from executive.control.loop import ControlLoop, Log
from executive.evaluation.vessel import slosh_frequency
from executive.execution.belief import Belief
from executive.execution.contact import (LEARN_SHIFT, LEARN_SHIFTS, SENSE_HOLD, ContactSense, SensedContact, learned_box,
                                        tool_shapes)
from executive.execution.judges import Judge
from executive.execution.monitor import Expected, Sample, SafetyMonitor
from executive.execution.motions import CycleCheck, Motions
from executive.motion import CollisionChecker
from executive.motion.collision import Attached, LearnedBox
from executive.motion.grasps import CollisionModels, Grasps
from executive.motion.poses import GraspGeometry
from executive.outcome import Outcome, Reason
from executive.robot import FLANGE_FRAME
from executive.sim.camera import WristCamera
from executive.sim.ft import WristFTSensor
from executive.sim.hardware import SimRobot
from executive.sim.model import ArmModel, Payload
from executive.sim.plant import Plant
from executive.sim.scene import SceneLayout, build_scene, vessel_inertia
from executive.sim.world import World
from executive.task.spec import TaskSpec

__all__ = ["Episode", "CycleCheck", "Streams"]

CHECKERS_KEPT = 6  #: collision models of recent cell states the episode keeps (≈ 4 MB each)
#: After a drive, before a look, the planner keeps the arm this many σ of the belief's spread from the cell
#: (:meth:`Episode.cell_margin`): at 2 σ a docking error beyond it is a 1-in-20 event per axis [chosen]
SPREAD_SIGMAS = 2.0
REACH = 1.0  #: m; the farthest the arm's shapes come from the base: the UR5e's 0.85 m reach, the Hand-E and a vessel
MARGIN_KEPT = 0.002  #: m; the arm keeps this clear of a widened cell where a motion begins [chosen]
MARGIN_FLOOR = 0.01  #: m; a margin narrowed below this is dropped: the planning padding covers tracking [chosen]


@dataclass(frozen=True, slots=True)
class Streams:
    """Independent random streams spawned from one seed, one per consumer.

    Attributes:
        ik: IK restart seeds. planner: OMPL seeds, one per plan. noise: the encoders' noise.
        ft: the wrist force/torque sensor's noise, bias and drift. camera: the wrist camera's noise and
        its mounting error. perception: the image processing's own random choices (RANSAC).
    """

    ik: np.random.Generator
    planner: np.random.Generator
    noise: np.random.Generator
    ft: np.random.Generator
    camera: np.random.Generator
    perception: np.random.Generator

    @classmethod
    def from_seed(cls, seed: int) -> "Streams":
        children = np.random.SeedSequence(seed).spawn(6)  # a child's stream depends only on (seed, its index)
        return cls(*(np.random.default_rng(c) for c in children))


class Episode(Motions):
    """The context of one task run (its motions: :class:`~executive.execution.motions.Motions`).

    Args:
        task: the validated task; its controller section says which law runs (see
            :meth:`~executive.task.spec.TaskSpec.with_controller`).
        gui: open PyBullet's GUI.
        connect_direct: keep DIRECT even with ``gui`` (tests of the GUI code path).
    """

    def __init__(self, task: TaskSpec, *, gui: bool = False, connect_direct: bool = False) -> None:
        self.task = task
        self.streams = Streams.from_seed(task.seed)
        # --- the world: what the physics holds (the judges' and the sensors' side)
        world_task = task.world()
        #: the episode's own directory for its generated scene files (the world's and the belief's), removed by
        #: :meth:`close`: a campaign of a thousand scenes leaves none behind
        self.files = Path(tempfile.mkdtemp(prefix="executive-episode-"))
        self._remove_files = weakref.finalize(self, shutil.rmtree, self.files, ignore_errors=True)  # also at exit
        try:
            self.world_layout: SceneLayout = build_scene(world_task.scene, root=self.files)
            self.world = World(self.world_layout, task.sim, gui=gui, connect_direct=connect_direct)
        except BaseException:
            self._remove_files()
            raise
        self.plant = Plant(task.plant, self.world, rng=self.streams.noise)
        v_true = world_task.scene.vessel
        self.monitor = SafetyMonitor(task.safety, self.world, task.sim.gravity, vessel=v_true,
                                     slosh_hz=slosh_frequency(v_true.radius - v_true.wall_thickness,
                                                              v_true.fill_height, task.sim.gravity))
        self.judge = Judge(self.world, self.world_layout)
        # --- the robot: its ports (sensors with their errors)
        tool_mass, tool_com = self.world.tool_mass_and_com()  # the gripper beyond the sensor, from its description
        ft = WristFTSensor(self.world, rng=self.streams.ft, tool_mass=tool_mass, tool_com=tool_com)
        camera = WristCamera(self.world, rng=self.streams.camera, hand_eye_error=task.plant.hand_eye_error,
                             in_hand_error=task.plant.in_hand_error)
        self.robot = SimRobot(self.world, self.plant, ft, camera)
        # --- the belief: the map, corrected by what the robot senses
        self.belief = Belief(task.scene, files=self.files)
        base = self.belief.layout.bodies["robot"]
        self.arm = ArmModel(base_xyz=base.xyz, base_yaw=base.yaw)  #: the controller's model (payload belief)
        self._kin_version = -1
        self._kin: ArmModel | None = None
        self._kin_base: tuple[float, ...] | None = None
        self._geometry: GraspGeometry | None = None
        self.controller_spec = task.controller
        self.controller: Controller = from_spec(task.controller, self.arm)
        #: the robot's own contact sensing; its dynamics model carries the believed payload (the base's pose does
        #: not enter the dynamics, so it never needs rebuilding)
        self.contact = ContactSense(ft, ArmModel(base_xyz=base.xyz, base_yaw=base.yaw), self.dt)
        self.sensed: SensedContact | None = None  #: the last contact the robot's sensors placed (for a retry)
        self.log = Log()
        self.loop = ControlLoop(self.plant, self.controller, self.log)
        self.q_hold = np.array(task.scene.robot.home, dtype=float)
        self.vessel_in_hand = False
        self.dock: str | None = None  #: the dock the last drive ended at (None: no drive yet, the start pose)
        self.plan_time = 0.0  #: planning wall time accumulated by the current step (s)
        self.perception_time = 0.0  #: wall time the run spent on images (rendering, detection, fitting), s
        self.step_deadline = math.inf  #: simulated time the current step must end by (s)
        self.step_name = ""
        self.substate_name = ""  #: the sub-state running now (set by the runner as it enters one)
        self.peak_handle_force = 0.0  #: largest hand force on the sash handle in the current step (N)
        #: called as ``frame(episode)`` every ``frame_every`` control cycles (a video recorder), or None
        self.frame: Callable[["Episode"], None] | None = None
        self.frame_every = 100
        self._in_hand: np.ndarray | None = None  # the camera's last look at the vessel in the fingers
        self.grasps: Grasps | None = None  #: the run's chosen grasps (made by the first grasp sub-state)
        self._checkers: dict[tuple, CollisionChecker] = {}
        self._margin = (-1, 0.0)  # (belief version, cell margin m): :meth:`cell_margin`
        self._carry_failure = Outcome.fail(Reason.NO_PLAN, "no upright carry path")
        self.controller.reset()

    def close(self) -> None:
        """Disconnect the world and remove the episode's scene files."""
        self.world.close()
        self._remove_files()

    @property
    def dt(self) -> float:
        return self.world.dt

    def judging(self, expect: Expected) -> tuple[Callable[[], Sample], Callable[..., Outcome | None],
                                                  Callable[[], None] | None]:
        """The judges for a motion that may make the contacts ``expect``: their per-cycle sample and limits, and
        the video recorder's hook (called every cycle; it draws every ``frame_every``-th), or None."""
        mon = self.monitor
        mon.reset_motion()
        mon.expect(expect, holding=self.vessel_in_hand)
        frame = None
        if self.frame is not None:
            world, every, record = self.world, self.frame_every, self.frame

            def frame() -> None:
                if world.steps % every == 0:
                    record(self)
        return mon.sample, mon.check, frame

    def robot_stopped(self, stop: Outcome) -> Outcome:
        """The verdict on a motion the robot's own contact sense stopped (:meth:`SafetyMonitor.after_contact`)."""
        return self.monitor.after_contact(stop)

    # ------------------------------------------------------------------ the belief's models
    @property
    def layout(self) -> SceneLayout:
        """The believed cell (the map corrected by what the robot sensed)."""
        return self.belief.layout

    def refresh_models(self) -> None:
        """Bring the models built from the belief (kinematics, goal poses, the grasps' collision models) up to it."""
        if self._kin_version != self.belief.version:
            base = self.layout.bodies["robot"]
            if self._kin is None or self._kin_base != (*base.xyz, base.yaw):
                self._kin = ArmModel(base_xyz=base.xyz, base_yaw=base.yaw)
                self._kin_base = (*base.xyz, base.yaw)
            self._geometry = GraspGeometry(self.layout)
            if self.grasps is not None:
                if self.grasps.models.layout is not self.layout:
                    self.grasps.models = CollisionModels(self.layout, padding=self.task.planning.padding)
                self.grasps.models.learn(self.belief.learned)  # the grasp, lift and carry-start checks see them too
            self._kin_version = self.belief.version

    @property
    def kin(self) -> ArmModel:
        """Kinematics for IK and planning, at the base pose the robot believes (never a payload)."""
        self.refresh_models()
        return self._kin

    @property
    def geometry(self) -> GraspGeometry:
        """The task's goal poses in the believed cell."""
        self.refresh_models()
        return self._geometry

    def fk_measured(self, frame: str | None = None) -> np.ndarray:
        """Where the robot's kinematics puts a frame (default the TCP) for the encoders' reading now, (4, 4)."""
        q, _ = self.robot.encoders()
        X = np.eye(4)
        X[:3, 3], X[:3, :3] = self.kin.fk(q) if frame is None else self.kin.fk(q, frame)
        return X

    def ft_force_world(self) -> np.ndarray:
        """The wrist F/T sensor's external force on the tool, turned into world axes by the robot's own kinematics, (3,)."""
        f, _ = self.robot.ft.read()
        return self.fk_measured(FLANGE_FRAME)[:3, :3] @ f

    # ------------------------------------------------------------------ collision models
    def checker(self, *, allowed: tuple[tuple[str, str], ...] = ()) -> CollisionChecker:
        """The planner's collision model of the cell as the robot believes it now (sash, vessel, what is held)."""
        b = self.belief
        opening = round(b.sash_opening, 3)
        if self.vessel_in_hand:
            vessel, attached = None, self.held_vessel()
        else:
            vessel, attached = (None if b.vessel_W is None else tuple(np.round(b.vessel_W, 3))), None
        fingers = round(self.robot.gripper.position(), 3)
        margin = self.cell_margin()
        key = (b.version, opening, vessel, attached is not None, allowed, fingers, margin)
        if key in self._checkers:
            self._checkers[key] = self._checkers.pop(key)  # most recently used last
        else:
            while len(self._checkers) >= CHECKERS_KEPT:  # ≈ 4 MB each; the task moves on from old states
                self._checkers.pop(next(iter(self._checkers)))
            self._checkers[key] = CollisionChecker(
                self.layout, sash_opening=opening, vessel_W=None if vessel is None else np.array(vessel),
                attached=attached, finger_opening=fingers, padding=self.task.planning.padding, allowed=allowed,
                learned=tuple(b.learned), cell_margin=margin)
        return self._checkers[key]

    def cell_margin(self) -> float:
        """How far (m) the planner keeps the arm from the believed cell beyond its padding: after a drive, until a
        fixture is seen, :data:`SPREAD_SIGMAS` times the belief's spread within the arm's reach
        (:meth:`~executive.execution.belief.Belief.unseen_spread`), but no more than the arm stands clear of it
        where that began (a margin it is already inside would leave it nowhere to go). Fixed for a belief."""
        if self._margin[0] != self.belief.version:
            want = SPREAD_SIGMAS * self.belief.unseen_spread(REACH)
            if want > 0.0:
                self._margin = (self.belief.version, 0.0)  # the plain model for the clearance below
                clear = self.checker().clearance(self.q_hold) - MARGIN_KEPT
                want = math.floor(min(want, clear) * 1e3) / 1e3  # whole millimetres: a few models, not one per pose
            self._margin = (self.belief.version, max(want, 0.0))
        return self._margin[1]

    def narrow_cell_margin(self) -> float:
        """Halve the cell margin for this belief (to 0 below :data:`MARGIN_FLOOR`), and return it: a widened cell
        that leaves a look no pose to reach is a preference given up, not a reason to fail."""
        m = self.cell_margin() / 2
        self._margin = (self.belief.version, math.floor(m * 1e3) / 1e3 if m >= MARGIN_FLOOR else 0.0)
        return self._margin[1]

    def feel(self, seconds: float, *, monitored: bool) -> tuple[Outcome, np.ndarray | None, np.ndarray, np.ndarray]:
        """Hold still ``seconds`` after the robot's stop and listen to what the contact goes on exerting.

        Returns the hold's outcome (a judged limit may end it), the wrist F/T's change from what the
        stopped motion started from (its first 20 ms;
        the mean over the hold, (6,); None if it had no baseline yet), and the observer's change of
        joint torque at the stop and at the end of the hold (its baseline frozen at the stop, so the
        residual converges on a contact that presses on), (6,) each. ``monitored``: whether the
        judges' limits apply meanwhile (not while the arm is known to stand in the contact).
        """
        base = self.contact.baseline_wrench()
        readings: list[np.ndarray] = []
        seen = [-1]
        detector = self.contact.detector

        def read(e: "Episode", s: Sample) -> Outcome | None:
            ft = e.robot.ft
            w = ft.read_raw_compensated()
            if ft.samples != seen[0]:
                seen[0] = ft.samples
                readings.append(w.copy())
            qm, qdm = e.loop.measured
            detector.hold(qm, qdm, e.robot.joint_torques())
            return None

        at_stop = detector.difference.copy()
        out = self.hold(seconds, check=read, monitored=monitored, sense=False)
        wrench = None if base is None or not readings else np.mean(readings, axis=0) - base
        return out, wrench, at_stop, detector.difference.copy()

    def sense_contact(self) -> SensedContact | None:
        """After a stop on a contact: hold still, read the wrist F/T and the joint torques, and place the contact.

        What changed (:meth:`feel`) is the contact's (:mod:`executive.execution.contact`): of the
        joint torques, the stop's (an impact, which the stop itself ends) or the hold's (a contact
        the arm goes on pressing), whichever is the larger. None: the robot felt nothing it could place.
        """
        _, wrench, at_stop, held = self.feel(SENSE_HOLD, monitored=False)
        thr = self.contact.detector.thresholds
        torque = held if np.max(np.abs(held) / thr) > np.max(np.abs(at_stop) / thr) else at_stop
        q, _ = self.robot.encoders()
        shapes = tool_shapes(self.robot.gripper.position(), self._held_shape())
        sensed = self.contact.locate(wrench, q, torque, self.fk_measured(), shapes, kin=self.kin)
        self.sensed = sensed
        return sensed

    def _held_shape(self) -> tuple[float, float, np.ndarray] | None:
        if not self.vessel_in_hand:
            return None
        v = self.task.scene.vessel
        return v.radius, v.height, self.in_hand()

    def learn(self, failure: Outcome) -> LearnedBox | None:
        """After an unplanned contact, add what the robot sensed of it to the planner's model.

        The robot places the contact with its own sensors (:meth:`sense_contact`) and assumes a
        padded box behind it (:func:`~executive.execution.contact.learned_box`); the next plans (a
        retry) go around it. Other failures, and a contact it could not place, teach nothing (None).
        """
        if failure.reason is not Reason.COLLISION:
            return None
        sensed = self.sense_contact()
        if sensed is None:
            return None
        box = learned_box(sensed, floor_z=self.layout.spec.bench.height)
        box = self._outside_the_robot(box, sensed)
        self.belief.learn(box)
        return box

    def _outside_the_robot(self, box: LearnedBox, sensed: SensedContact) -> LearnedBox:
        """``box`` moved away from the robot, along the sensed force, until the robot as it stands (padded) is clear
        of it: the space the arm and what it holds occupy now is known to be free, while the point and the
        direction the sensors give are not exact (joint torques place a contact to centimetres)."""
        checker, q = self.checker(), self.q_hold
        u = -np.asarray(sensed.normal_W, float)
        u[2] = 0.0 if abs(u[2]) < 0.9 else u[2]
        u /= max(float(np.linalg.norm(u)), 1e-9)
        c = np.asarray(box.center, float)
        for k in range(LEARN_SHIFTS + 1):
            moved = LearnedBox(tuple(c + u * (k * LEARN_SHIFT)), box.half_size)
            if not checker.occupying(q, moved):
                return moved
        return moved

    def in_hand(self) -> np.ndarray:
        """Where the held vessel's bottom centre sits in the TCP frame (m, (3,)), as the wrist camera sees it.

        Looked at once per grasp (and again before a retry, :meth:`look_again`), with the camera's
        error (``plant.in_hand_error`` per axis): the fingers centre the vessel across the pads
        but not along them, so every placement is aimed by this.
        """
        if self._in_hand is None:
            self._in_hand = self.robot.camera.in_hand()
        return self._in_hand

    def look_again(self) -> None:
        """Forget the camera's look at the held vessel (a new grasp, or a retry): the next use measures anew."""
        self._in_hand = None

    def held_vessel_bottom(self) -> np.ndarray:
        """Where the robot believes the held vessel's bottom centre is now (world of the belief), (3,)."""
        X = self.fk_measured()
        return X[:3, :3] @ self.in_hand() + X[:3, 3]

    def believed_payload(self) -> tuple[float, np.ndarray]:
        """The held vessel as the robot knows it: the map's mass (kg) and its centre of mass in the flange frame
        (m, (3,)), where the in-hand look put it."""
        m, zc, _ = vessel_inertia(self.task.scene)
        X_WT = self.fk_measured()
        X_WF = self.fk_measured(FLANGE_FRAME)
        com_W = self.held_vessel_bottom() + X_WT[:3, :3] @ np.array([0.0, zc, 0.0])  # the vessel's axis: TCP +y
        return m, X_WF[:3, :3].T @ (com_W - X_WF[:3, 3])

    def take_vessel(self) -> None:
        """The vessel is now in the fingers: every model the robot keeps carries it (its controller's the
        task's ``model_payload_mass``, the F/T compensation and the observer the map's vessel, where the
        camera sees it in the fingers), and the belief no longer has it standing anywhere."""
        self.vessel_in_hand = True
        self.look_again()  # a new grasp: the camera looks at where the vessel now sits in the fingers
        self.arm.set_payload(self.plant.model_payload())  # what the controller's model believes it holds
        m, com_F = self.believed_payload()
        self.robot.ft.set_payload(m, (float(com_F[0]), float(com_F[1]), float(com_F[2])))
        zc = vessel_inertia(self.task.scene)[1]
        com_T = self.in_hand() + np.array([0.0, zc, 0.0])
        self.contact.model.set_payload(Payload(m, tuple(float(c) for c in com_T), ((0.0,) * 3,) * 3))
        self.belief.vessel_put_down(None)

    def let_go_of_vessel(self) -> None:
        """The fingers opened and the vessel stays where the robot put it: it believes it there."""
        bottom = self.held_vessel_bottom()
        self.vessel_in_hand = False
        self.arm.set_payload(None)
        self.robot.ft.set_payload(0.0)
        self.contact.model.set_payload(None)
        self.belief.vessel_put_down(bottom)

    def held_vessel(self) -> Attached:
        """The held vessel as the planner (and the camera's occlusion check) sees it: where the camera saw it in the
        fingers, to the millimetre."""
        X = np.eye(4)
        X[:3, :3] = self.geometry.R_vessel.T  # upright in the nominal grasp orientation
        X[:3, 3] = np.round(self.in_hand(), 3)  # to the millimetre: nearby looks share a collision model
        v = self.task.scene.vessel
        return Attached(v.radius, v.height, X)

    # ------------------------------------------------------------------ motions
