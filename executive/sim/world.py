"""The physics world: the lab cell in PyBullet (through :mod:`executive.sim.bullet`, the one adaptor).

Builds the cell from a :class:`~executive.sim.scene.SceneLayout`; drives the UR5e by torque only
(velocity motors off, commands saturated at its limits) and the Hand-E as a force-limited servo;
reads back what a cell's sensors and a careful observer would (joints, poses, the sash, contacts).

What is physical here:
* The grasp is finger friction: no constraint ever attaches the vessel to the gripper.
* The sash is a prismatic joint. Its guides' Coulomb friction/stiction is a zero-velocity
  motor whose force is capped at the configured friction (the constraint-solver way to get
  stiction), its counterweight an upward force applied every step (sash weight minus the
  configured deficit), its viscous damping the URDF's joint damping.
* Nothing is teleported once a task runs: :meth:`World.reset_arm` exists for setting up a
  scene before the clock starts and refuses once it has.
Plant-only knobs (the controller's model never sees them): link-mass scaling, joint friction.
"""

from __future__ import annotations

import math
import time as _time
from pathlib import Path

import numpy as np
import pinocchio as pin

from executive.errors import SimulatorError
from executive.robot import (ARM_JOINTS, BASE_JOINTS, CAMERA_FRAME, FINGER_JOINTS, FINGER_OPEN, FT_JOINT, MOBILE_URDF,
                            TCP_FRAME, TORQUE_LIMITS)
from executive.sim.base import WheelDrive
from executive.sim.bullet import (Client, Contact, add_textured_square, check_display, pb, render_orbit, render_pinhole,
                                  rigid_link_pairs)
from executive.sim.image import write_png
from executive.sim.scene import SceneLayout
from executive.sim.tags import CELLS, texture_size
from executive.task.scene import SimSpec

__all__ = ["Contact", "World"]

_ORIGIN = (0.0, 0.0, 0.0)


class World:
    """The simulated lab cell.

    Args:
        layout: scene geometry from :func:`executive.sim.scene.build_scene`.
        sim: physics settings (time step, gravity, solver).
        gui: open PyBullet's GUI (needs a display) and pace the simulation to real time.
        connect_direct: keep a DIRECT connection even when ``gui`` is set; exercises the GUI
            code path (camera, pacing) headless, for tests.
    """

    def __init__(self, layout: SceneLayout, sim: SimSpec, *, gui: bool = False, connect_direct: bool = False) -> None:
        self.layout = layout
        self.sim = sim
        self.gui = gui
        if gui and not connect_direct:
            check_display()
        mode = pb.GUI if gui and not connect_direct else pb.DIRECT
        self._c = pb.connect(mode)
        if self._c < 0:
            raise SimulatorError("could not connect to the PyBullet physics server")
        self._p = Client(self._c)
        p = self._p
        p.resetSimulation()
        p.setGravity(0.0, 0.0, -sim.gravity)
        p.setPhysicsEngineParameter(fixedTimeStep=sim.time_step, numSolverIterations=sim.solver_iterations, numSubSteps=0,
                                    solverResidualThreshold=sim.solver_residual)
        self.dt, self._t, self._started = sim.time_step, 0.0, False
        self._wall0: float | None = None
        if gui:
            p.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0)
            p.configureDebugVisualizer(pb.COV_ENABLE_SHADOWS, 1)
            p.resetDebugVisualizerCamera(cameraDistance=2.0, cameraYaw=60.0, cameraPitch=-25.0, cameraTargetPosition=[0.6, -0.1, 0.7])

        self._ids, self._links, self._names_by_id = {}, {}, {}  # name → id, name → {link → index}, id → name
        for body in layout.bodies.values():
            quat = pb.getQuaternionFromEuler((0.0, 0.0, body.yaw))
            flags = pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_IMPLICIT_CYLINDER  # true cylinders, no hull margin
            if body.name == "robot":
                flags |= pb.URDF_USE_SELF_COLLISION  # the arm and gripper can strike themselves (but: rigid_link_pairs)
            urdf, xyz, quat = ((MOBILE_URDF, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)) if body.mobile  # on its planar joints
                               else (body.urdf, body.xyz, quat))
            try:
                uid = p.loadURDF(str(urdf), xyz, quat, useFixedBase=body.fixed, flags=flags)
            except pb.error as exc:
                raise SimulatorError(f"PyBullet could not load {body.urdf}: {exc}") from None
            self._ids[body.name] = uid
            self._names_by_id[uid] = body.name
            links = {p.getBodyInfo(uid)[0].decode(): -1}
            for j in range(p.getNumJoints(uid)):
                info = p.getJointInfo(uid, j)
                links[info[12].decode()] = j
            self._links[body.name] = links
        # the printed tags: textured squares (no collision, no mass), each with its quiet zone
        self._tag_bodies = [add_textured_square(p, texture_size(t), CELLS + 2, X, layout.tag_textures[t.id])
                            for t, _, X in layout.tags]
        self.robot = self._ids["robot"]
        for a, b in rigid_link_pairs(p, self.robot):
            p.setCollisionFilterPair(self.robot, self.robot, a, b, enableCollision=0)
        self._link_names = {(b, i): n for b, ls in self._links.items() for n, i in ls.items()}
        self._qualified = {(self._ids[b], i): f"{b}.{n}" for b, ls in self._links.items() for n, i in ls.items()}
        # base inertial frames: PyBullet's base pose is the CoM's; keep the offset to the URDF frame
        self._com_offset = {uid: np.array(p.getDynamicsInfo(uid, -1)[3]) for uid in self._ids.values()}
        self._joint_index = {p.getJointInfo(self.robot, j)[1].decode(): j for j in range(p.getNumJoints(self.robot))}
        self.arm = [self._joint_index[n] for n in ARM_JOINTS]
        self.fingers = [self._joint_index[n] for n in FINGER_JOINTS]
        self.tcp = self._links["robot"][TCP_FRAME]
        self._ft_joint = self._joint_index[FT_JOINT]  # flange → gripper: where the wrist F/T sensor sits
        rb, bj = layout.bodies["robot"], [self._joint_index[n] for n in BASE_JOINTS if n in self._joint_index]
        for j, v in zip(bj, (*rb.xyz[:2], rb.yaw)):  # a driving base stands at its pose on its planar joints
            p.resetJointState(self.robot, j, float(v), 0.0)
        #: the wheels and odometry of a driving base (:mod:`executive.sim.base`), or None for a base on the floor
        self.base = WheelDrive(lambda: p.getJointStates(self.robot, bj), lambda v, f: p.setJointMotorControlArray(
            self.robot, bj, pb.VELOCITY_CONTROL, targetVelocities=v, forces=f), self.dt) if rb.mobile else None

        # Torque control: switch off the default velocity motors that would fight it.
        p.setJointMotorControlArray(self.robot, self.arm, pb.VELOCITY_CONTROL, forces=[0.0] * 6)
        # Sash: friction as a capped zero-velocity motor; counterweight applied in step().
        self.station = self._ids["station"]
        self._sash = self._links["station"]["sash"]
        sash = layout.spec.station.sash
        p.resetJointState(self.station, self._sash, sash.initial_opening, 0.0)
        p.setJointMotorControl2(self.station, self._sash, pb.VELOCITY_CONTROL, targetVelocity=0.0, force=sash.friction)
        self._counterweight_vec = (0.0, 0.0, sash.mass * sim.gravity - sash.counterbalance_deficit)
        p.changeDynamics(self.station, self._sash, linearDamping=0.0, angularDamping=0.0, jointDamping=sash.damping)
        self.vessel = self._ids["vessel"]
        if sim.sleeping:
            p.changeDynamics(self.vessel, -1, activationState=pb.ACTIVATION_STATE_ENABLE_SLEEPING)
        for uid in self._ids.values():  # PyBullet's default 0.04 linear damping is not in any model
            for link in range(-1, p.getNumJoints(uid)):
                p.changeDynamics(uid, link, linearDamping=0.0, angularDamping=0.0, frictionAnchor=int(sim.friction_anchor))

        self._tau_limit, self._tau_low = np.array(TORQUE_LIMITS), -np.array(TORQUE_LIMITS)
        self._steps = 0  #: physics steps taken since the clock started
        self._ext: list[tuple[int, int, list[float], list[float]]] = []
        self._cmd = np.zeros(6)
        self.last_tau = np.zeros(6)  #: torque actually applied in the last step (after saturation), N·m

        # The Hand-E's fingers are one rack-and-pinion: couple them (equal travel) as the
        # hardware does. This is the gripper's own mechanism, not a constraint on the vessel.
        gear = p.createConstraint(self.robot, self.fingers[0], self.robot, self.fingers[1], pb.JOINT_GEAR,
                                  [1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        p.changeConstraint(gear, gearRatio=-1.0, maxForce=1000.0, erp=0.2)

        home = layout.spec.robot.home
        self.reset_arm(np.array(home))
        g = layout.spec.gripper
        self.grip_force = g.grip_force
        self.finger_speed = g.speed
        for j in self.fingers:
            p.resetJointState(self.robot, j, FINGER_OPEN)
        self.set_gripper(FINGER_OPEN)
        # No settling phase: true cylinders (URDF_USE_IMPLICIT_CYLINDER) rest on the exact surface
        # (within 0.01 mm), so the first step's contact peaks at ≈ 6 N instead of the 27 N pop a
        # convex hull's 1 mm margin gave, and nothing is moved before the clock starts.

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Disconnect from the physics server (idempotent)."""
        if self._c >= 0:
            try:
                pb.disconnect(physicsClientId=self._c)
            except pb.error:
                pass
            self._c = -1

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def time(self) -> float:
        """Simulated time since the first step (s)."""
        return self._t

    # ------------------------------------------------------------------ setup-only
    def reset_arm(self, q: np.ndarray) -> None:
        """Place the arm at ``q`` (rad, (6,)) at rest. Only before the first step: no teleporting."""
        if self._started:
            raise SimulatorError("reset_arm after the simulation started would teleport the robot")
        for j, v in zip(self.arm, np.asarray(q, dtype=float)):
            self._p.resetJointState(self.robot, j, float(v), 0.0)

    def reset_sash(self, opening: float) -> None:
        """Stand the sash at ``opening`` (m above closed), at rest. Only before the first step."""
        if self._started:
            raise SimulatorError("reset_sash after the simulation started would teleport the sash")
        self._p.resetJointState(self.station, self._sash, float(opening), 0.0)

    def reset_object(self, name: str, xyz: np.ndarray, R: np.ndarray | None = None) -> None:
        """Place a free body's URDF frame at ``xyz`` (m) / ``R``, at rest. Only before the first step."""
        if self._started:
            raise SimulatorError(f"reset_object({name!r}) after the simulation started would teleport it")
        uid = self._ids[name]
        R = np.eye(3) if R is None else np.asarray(R, float)
        quat = pin.Quaternion(R).coeffs().tolist()  # x, y, z, w: PyBullet's order
        self._p.resetBasePositionAndOrientation(uid, (np.asarray(xyz, float) + R @ self._com_offset[uid]).tolist(), quat)
        self._p.resetBaseVelocity(uid, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])

    def reset_fingers(self, opening: float) -> None:
        """Place both fingers at ``opening`` (m per finger) and hold them there. Only before the first step."""
        if self._started:
            raise SimulatorError("reset_fingers after the simulation started would teleport the fingers")
        for j in self.fingers:
            self._p.resetJointState(self.robot, j, float(opening), 0.0)
        self.set_gripper(opening)

    def constraints(self) -> list[tuple[str, str, str, str]]:
        """Every PyBullet constraint in the world as (body, link, body, link) names."""
        out = []
        for k in range(self._p.getNumConstraints()):
            info = self._p.getConstraintInfo(self._p.getConstraintUniqueId(k))
            pa, la, cb, lb = info[0], info[1], info[2], info[3]
            na, nb = self._names_by_id.get(pa, str(pa)), self._names_by_id.get(cb, str(cb))
            out.append((na, self._link_name(na, la), nb, self._link_name(nb, lb)))
        return out

    # ------------------------------------------------------------------ reference dynamics
    def reference_mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """PyBullet's own M(q) of the robot, all 8 joints (6 arm + 2 fingers), for cross-checking models."""
        return np.array(self._p.calculateMassMatrix(self.robot, [float(v) for v in q]))

    def reference_inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """PyBullet's own τ(q, q̇, q̈) of the robot, all 8 joints, under this world's gravity."""
        return np.array(self._p.calculateInverseDynamics(self.robot, *([float(v) for v in a] for a in (q, qd, qdd))))

    # ------------------------------------------------------------------ plant knobs
    def set_joint_friction(self, viscous: np.ndarray, coulomb: np.ndarray) -> None:
        """Joint friction of the plant (not of any model): τ_f = −b·q̇ − τ_c·sign(q̇), sticking below τ_c.

        Both act inside Bullet's step, implicitly: the viscous part is the joint damping, the
        Coulomb part a zero-velocity motor capped at τ_c (the sash's friction is the same).  An
        explicit τ_c·tanh(q̇/ε) term is unstable at 1 kHz on the light wrist for any small ε.
        """
        for j, b in zip(self.arm, np.asarray(viscous, dtype=float).reshape(6)):
            self._p.changeDynamics(self.robot, j, jointDamping=float(b))
        self._p.setJointMotorControlArray(self.robot, self.arm, pb.VELOCITY_CONTROL, targetVelocities=[0.0] * 6,
                                          forces=[float(c) for c in np.asarray(coulomb, dtype=float).reshape(6)])

    def scale_link_masses(self, scale: float, links: tuple[str, ...] = ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link")) -> None:
        """Scale the plant's link masses and inertias by ``scale`` (CoMs unchanged)."""
        for name in links:
            li = self._links["robot"][name]
            info = self._p.getDynamicsInfo(self.robot, li)
            self._p.changeDynamics(self.robot, li, mass=info[0] * scale, localInertiaDiagonal=[v * scale for v in info[2]])

    def apply_external_force(self, body: str, link: str, force_W: np.ndarray, point_W: np.ndarray | None = None) -> None:
        """Apply a force (N, world frame) at a point (world frame; default the link origin) during the next step only."""
        uid = self._ids[body]
        li = self._links[body][link]
        if point_W is None:
            point_W = self.link_pose(body, link)[0]
        self._ext.append((uid, li, [float(v) for v in force_W], [float(v) for v in point_W]))

    # ------------------------------------------------------------------ actuation
    def set_gripper(self, opening: float, force: float | None = None) -> None:
        """Command each finger to ``opening`` metres (0 = closed, 0.025 = open), force-limited.

        Closing onto an object, the servo stalls against it and squeezes with ``force``
        (N per finger, default the scene's grip force): Hand-E's force-limited behaviour.
        """
        f = self.grip_force if force is None else float(force)
        target = float(np.clip(opening, 0.0, FINGER_OPEN))
        for j in self.fingers:
            self._p.setJointMotorControl2(self.robot, j, pb.POSITION_CONTROL, targetPosition=target, force=f,
                                          maxVelocity=self.finger_speed, positionGain=0.05)

    @property
    def saturated(self) -> np.ndarray:
        """Which joints' last command reached the torque limit, (6,) bool."""
        return np.abs(self._cmd) >= self._tau_limit

    def step(self, tau: np.ndarray) -> None:
        """Apply arm torques (N·m, (6,), saturated at the UR5e limits) and advance one time step (every cycle:
        plain PyBullet calls with the client id; a reduction or a wrapper costs more than the maths)."""
        if self._wall0 is None:
            self._wall0 = _time.perf_counter()
        self._started = True
        cmd = tau if type(tau) is np.ndarray else np.asarray(tau, dtype=float)
        if not math.isfinite(sum(cmd.tolist())):  # NaN or ±inf in any joint
            raise SimulatorError(f"non-finite torque command {cmd}")
        self._cmd = cmd
        applied = self.last_tau = np.minimum(np.maximum(cmd, self._tau_low), self._tau_limit)  # a new array
        cid = self._c
        if self.base is not None:
            self.base.update()
        pb.setJointMotorControlArray(self.robot, self.arm, pb.TORQUE_CONTROL, forces=applied.tolist(), physicsClientId=cid)
        pb.applyExternalForce(self.station, self._sash, self._counterweight_vec, _ORIGIN, pb.LINK_FRAME, physicsClientId=cid)
        if self._ext:
            for uid, li, fw, xw in self._ext:
                pb.applyExternalForce(uid, li, fw, xw, pb.WORLD_FRAME, physicsClientId=cid)
            self._ext.clear()
        pb.stepSimulation(physicsClientId=cid)
        self._steps += 1
        self._t = self._steps * self.dt
        if self.gui:
            lag = self._wall0 + self._t - _time.perf_counter()
            if lag > 0:
                _time.sleep(lag)

    # ------------------------------------------------------------------ sensing
    def arm_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (rad) and velocities (rad/s), each (6,) (new arrays)."""
        a, b, c, d, e, f = pb.getJointStates(self.robot, self.arm, physicsClientId=self._c)
        return np.array((a[0], b[0], c[0], d[0], e[0], f[0])), np.array((a[1], b[1], c[1], d[1], e[1], f[1]))

    def finger_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Finger positions (m, 0 closed … 0.025 open) and their servo forces (N), each (2,)."""
        s = self._p.getJointStates(self.robot, self.fingers)
        return np.array([x[0] for x in s]), np.array([abs(x[3]) for x in s])

    def link_pose(self, body: str, link: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation matrix (3, 3) of a link frame (the URDF link frame)."""
        uid, li = self._ids[body], self._links[body][link]
        pos, quat = (self._p.getBasePositionAndOrientation(uid) if li == -1
                     else self._p.getLinkState(uid, li, computeForwardKinematics=True)[4:6])
        return np.array(pos), np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)

    # ------------------------------------------------------------------ wrist F/T sensor (raw physics)
    def enable_ft_sensor(self) -> None:
        """Measure the wrench across the flange → gripper joint (the UR5e's wrist F/T sensor's place)."""
        pb.enableJointForceTorqueSensor(self.robot, self._ft_joint, 1, physicsClientId=self._c)

    def flange_wrench(self) -> tuple[float, ...]:
        """The wrench (N, N·m) the flange exerts on the gripper, in its mounting frame (:meth:`flange_pose`)."""
        return pb.getJointState(self.robot, self._ft_joint, physicsClientId=self._c)[2]

    def flange_pose(self, velocity: bool = False) -> tuple:
        """The F/T sensor's frame in the world: position (3,), rotation (3, 3) [, linear velocity (3,) m/s]."""
        st = pb.getLinkState(self.robot, self._ft_joint, computeLinkVelocity=int(velocity),
                             computeForwardKinematics=True, physicsClientId=self._c)
        R = np.array(pb.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        return (np.array(st[4]), R, np.array(st[6])) if velocity else (np.array(st[4]), R)

    def tool_mass_and_com(self) -> tuple[float, tuple[float, float, float]]:
        """Mass (kg) of everything beyond the F/T sensor and its centre of mass in the sensor frame (m)."""
        cid, links = self._c, [self._ft_joint]
        for li in range(self._ft_joint + 1, pb.getNumJoints(self.robot, physicsClientId=cid)):
            if pb.getJointInfo(self.robot, li, physicsClientId=cid)[16] in links:  # its parent is beyond the sensor
                links.append(li)
        m = np.array([pb.getDynamicsInfo(self.robot, li, physicsClientId=cid)[0] for li in links])
        c = np.array([pb.getLinkState(self.robot, li, computeForwardKinematics=True, physicsClientId=cid)[0]
                      for li in links])  # each link's centre of mass, world
        p0, R = self.flange_pose()
        com = R.T @ ((m @ c) / m.sum() - p0)
        return float(m.sum()), (float(com[0]), float(com[1]), float(com[2]))

    steps = property(lambda self: self._steps, doc="Physics steps taken since the clock started.")

    def tcp_position(self) -> tuple[float, float, float]:
        """TCP position in the world (m), as floats: the per-cycle read where orientation is not needed."""
        return pb.getLinkState(self.robot, self.tcp, computeForwardKinematics=True, physicsClientId=self._c)[4]

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (3,) and rotation (3, 3) in the world frame."""
        return self.link_pose("robot", TCP_FRAME)

    def body_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Pose of a body's URDF base frame (not its centre of mass): position (3,), rotation (3, 3)."""
        uid = self._ids[name]
        pos, quat = self._p.getBasePositionAndOrientation(uid)  # PyBullet reports the CoM frame
        R = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return np.array(pos) - R @ self._com_offset[uid], R

    def axis_and_velocity(self, name: str) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """A free body's z axis in the world and its CoM velocity (m/s), as float triples: the monitors' per-cycle read."""
        uid, cid = self._ids[name], self._c
        x, y, z, w = pb.getBasePositionAndOrientation(uid, physicsClientId=cid)[1]
        axis = (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))
        return axis, pb.getBaseVelocity(uid, physicsClientId=cid)[0]

    def sash_state(self) -> tuple[float, float]:
        """Sash opening above closed (m) and its velocity (m/s)."""
        s = self._p.getJointState(self.station, self._sash)
        return float(s[0]), float(s[1])

    def contacts(self, body_a: str, body_b: str | None = None, *, link_a: str | None = None) -> list[Contact]:
        """Contact points of ``body_a`` (optionally one of its links) with ``body_b`` (or anything)."""
        kw: dict = {"bodyA": self._ids[body_a], "bodyB": -1 if body_b is None else self._ids[body_b],
                    "linkIndexA": -2 if link_a is None else self._links[body_a][link_a]}  # PyBullet's "any"
        out = []
        for c in self._p.getContactPoints(**kw):
            if c[8] > 0.0:  # a speculative manifold point, not touching
                continue
            nb = self._names_by_id.get(c[2], str(c[2]))
            out.append(Contact(
                body_a=body_a, link_a=self._link_name(body_a, c[3]), body_b=nb, link_b=self._link_name(nb, c[4]),
                position=np.array(c[5]), distance=float(c[8]), normal=np.array(c[7]), normal_force=float(c[9]),
                friction_force=-(c[10] * np.array(c[11]) + c[12] * np.array(c[13])),
            ))
        return out

    def force_on(self, body_a: str, body_b: str, link_b: str) -> tuple[float, float, float]:
        """Contact force (N, world) that ``body_b``'s link exerts on ``body_a``: normal + friction, a cheap per-cycle read."""
        fx = fy = fz = 0.0
        li = self._links[body_b][link_b]
        for c in pb.getContactPoints(bodyA=self._ids[body_a], bodyB=self._ids[body_b], linkIndexB=li, physicsClientId=self._c):
            if c[8] <= 0.0:
                n, f1, d1, f2, d2 = c[9], c[10], c[11], c[12], c[13]
                fx += n * c[7][0] - f1 * d1[0] - f2 * d2[0]
                fy += n * c[7][1] - f1 * d1[1] - f2 * d2[1]
                fz += n * c[7][2] - f1 * d1[2] - f2 * d2[2]
        return fx, fy, fz

    def touching_ids(self) -> list[tuple[int, int, int, int, float, tuple[float, float, float]]]:
        """Every touching contact point: ``(body A, link A, body B, link B, normal force N, point on A)`` as ids
        (:meth:`qualified` names them); one ``getContactPoints`` for the whole cell, the monitors' per-cycle read."""
        return [(c[1], c[3], c[2], c[4], c[9], c[5]) for c in pb.getContactPoints(physicsClientId=self._c) if c[8] <= 0.0]

    def qualified(self, body: int, link: int) -> str:
        """``body.link`` of a body and link id (the names the monitors and reports use)."""
        return self._qualified[body, link]

    def ids(self, body: str, link: str | None = None) -> int:
        """The id of a named body, or of one of its links (−1 the base)."""
        return self._ids[body] if link is None else self._links[body][link]

    def contact_force(self, body_a: str, body_b: str | None = None, *, link_a: str | None = None) -> float:
        """Sum of normal contact forces (N) between two named bodies (or ``body_a`` and anything)."""
        return float(sum(c.normal_force for c in self.contacts(body_a, body_b, link_a=link_a)))

    def _link_name(self, body: str, index: int) -> str:
        return self._link_names.get((body, index), str(index))

    # ------------------------------------------------------------------ images
    def camera_pose(self) -> np.ndarray:
        """The wrist camera's optical frame in the world as the URDF mounts it, (4, 4) (:mod:`executive.sim.camera`)."""
        X = np.eye(4)
        X[:3, 3], X[:3, :3] = self.link_pose("robot", CAMERA_FRAME)
        return X

    def render_camera(self, X_WC: np.ndarray, K: np.ndarray, size: tuple[int, int], *, near: float, far: float
                      ) -> tuple[np.ndarray, np.ndarray]:
        """RGB and depth of a pinhole camera at ``X_WC`` (:func:`executive.sim.bullet.render_pinhole`)."""
        return render_pinhole(self._p, X_WC, K, size, near=near, far=far)

    def render(self, path: str | Path | None = None, *, width: int = 640, height: int = 480,
               target: tuple[float, float, float] = (0.65, -0.12, 0.75), distance: float = 1.9,
               yaw: float = 235.0, pitch: float = -28.0, fov: float = 50.0) -> np.ndarray:
        """Render the scene headless from an orbiting viewpoint (TinyRenderer, shadows on); returns RGB
        (H, W, 3) uint8, writes a PNG if ``path``."""
        rgb = render_orbit(self._p, (width, height), target=target, distance=distance, yaw=yaw, pitch=pitch, fov=fov)
        if path is not None:
            write_png(path, rgb)
        return rgb
