"""The Franka Panda: kinematics, bounded Cartesian motions and a force-limited, gear-coupled gripper.

IK answers come from PyBullet (with null-space arguments of the right length) and are
checked, and refined when needed, by an independent forward kinematics of the URDF chain.
Every motion runs for a bounded number of physics steps and reports what it reached.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arrange.sim.bullet import pb, pybullet_data
from arrange.sim.types import JointInfo, Pose, joint_infos, joint_states, link_state
from arrange.sim.world import SimError, World

PANDA_URDF = "franka_panda/panda.urdf"
TOOL_LINK = "panda_grasptarget"  # between the finger pads, 0.105 m below the hand frame
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
HOME_Q = (0.0, -0.55, 0.0, -2.35, 0.0, 1.80, math.pi / 4)  # tool about 0.3 m in front, pointing down
MAX_FINGER_WIDTH = 0.08
IK_SCATTER = 0.8  # rad, spread of the starting postures `ik_pose` tries about the current one


@dataclass(frozen=True)
class ArmParams:
    """Tunables of the arm: motor strengths, control rates, tolerances and grip physics."""

    arm_force_scale: float = 1.0  # fraction of the URDF effort limits used by the arm motors
    position_gain: float = 0.3
    velocity_gain: float = 1.0
    waypoint_spacing: float = 0.04  # m between IK solves along a line (joints interpolated between)
    waypoint_turn: float = 0.25  # rad of wrist turn between IK solves
    max_waypoints: int = 200
    turn_speed: float = 3.0  # rad/s mean wrist turn rate
    joint_speed: float = 1.4  # rad/s mean speed of the fastest joint along a line (peak pi/2 times more)
    posture_gain: float = 0.2  # fraction of the way toward the rest posture per IK solve (null space)
    max_joint_step: float = 0.2  # rad, largest joint change between waypoints (else more waypoints)
    wrist_margin: float = 0.25  # rad kept from the wrist limits when choosing between equivalent yaws
    min_move_time: float = 0.05  # s, shortest motion
    max_move_steps: int = 2400  # bound on the steps of one line
    settle_steps: int = 120  # at most this many extra steps to settle at the end of a line
    reach_tol: float = 0.002  # m, tool position error that counts as reached
    settle_tol: float = 0.001  # m, settling at the end of a line stops at this error
    check_every: int = 8  # steps between samples of the tool's deviation from its path
    ik_tol: float = 0.001  # m, FK-checked IK position error accepted
    ik_orn_tol: float = 0.02  # rad, FK-checked IK orientation error accepted
    ik_iterations: int = 100
    refine_iterations: int = 30
    joint_margin: float = 0.01  # rad, kept from every joint limit
    finger_force: float = 20.0  # N per finger
    finger_speed: float = 0.2  # m/s, finger motor velocity limit (the URDF's)
    gear_force: float = 50.0  # N, strength of the gear constraint between the fingers
    finger_friction: float = 1.2
    finger_spinning_friction: float = 0.1
    finger_rolling_friction: float = 0.0001
    finger_friction_anchor: bool = False  # anchors at start (see anchor_while_holding)
    anchor_while_holding: bool = True  # friction anchors on while gripping, off while opening
    release_unstick_steps: int = 2  # opening: steps the pads skip collisions, dropping anchored contacts
    finger_stiffness: float = 1e6  # N/m, contact stiffness of the finger pads (the URDF's soft 3e4 lets
    finger_damping: float = 1e3  # pads sink in and makes many contact points, which is slow and sloppy)
    grip_steps: int = 60  # steps allowed for the fingers to close or open

    def __post_init__(self) -> None:
        positive = (
            "arm_force_scale", "position_gain", "velocity_gain", "reach_tol", "settle_tol", "ik_tol", "ik_orn_tol",
            "finger_force", "finger_speed", "gear_force", "max_joint_step", "finger_stiffness", "finger_damping",
            "waypoint_spacing", "waypoint_turn", "turn_speed", "joint_speed", "min_move_time",
        )
        for name in positive:
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"{name}: expected a positive number, got {v!r}")
        for name in ("max_waypoints", "max_move_steps", "ik_iterations", "grip_steps", "check_every"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"{name}: expected an integer >= 1, got {v!r}")
        for name in ("settle_steps", "refine_iterations", "release_unstick_steps"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 0):
                raise ValueError(f"{name}: expected an integer >= 0, got {v!r}")
        for name in ("finger_friction", "finger_spinning_friction", "finger_rolling_friction", "joint_margin",
                     "posture_gain", "wrist_margin"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"{name}: expected a non-negative number, got {v!r}")


@dataclass(frozen=True)
class IKResult:
    """Joint angles for a tool pose and their forward-kinematics check."""

    q: tuple[float, ...]
    pos_error: float  # m, |FK(q) - target|
    orn_error: float  # rad, angle between FK(q) and the target orientation
    ok: bool


@dataclass(frozen=True)
class MoveResult:
    """The outcome of one Cartesian line: reached or not, with the final tool error and the cost."""

    reached: bool
    steps: int
    pos_error: float
    ik_failures: int
    max_ik_error: float
    max_deviation: float = 0.0  # m, largest sampled distance of the tool from its commanded path point


@dataclass(frozen=True)
class GripResult:
    """The outcome of opening or closing the fingers: the final gap between them."""

    gap: float
    steps: int


# --- pure kinematics of the URDF chain -----------------------------------------


@dataclass(frozen=True)
class _ChainJoint:
    origin: np.ndarray  # 4x4 transform from the parent link frame to the joint frame
    axis: np.ndarray
    kind: str  # "revolute", "prismatic" or "fixed"


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = float(axis[0]), float(axis[1]), float(axis[2])
    c, s = math.cos(angle), math.sin(angle)
    C = 1 - c
    return np.array([
        [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
        [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
        [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
    ])


class Chain:
    """Forward kinematics of a serial URDF chain from its root link to `tip`, in pure numpy."""

    def __init__(self, urdf: Path, tip: str) -> None:
        root = ET.parse(urdf).getroot()
        by_child: dict[str, ET.Element] = {}
        for joint_el in root.findall("joint"):
            child = joint_el.find("child")
            if child is not None:
                by_child[str(child.get("link"))] = joint_el
        chain: list[_ChainJoint] = []
        link = tip
        for _ in range(len(by_child) + 1):
            found = by_child.get(link)
            if found is None:
                break
            el = found
            o = el.find("origin")
            xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            T = np.eye(4)
            T[:3, :3] = _rpy_matrix(rpy[0], rpy[1], rpy[2])
            T[:3, 3] = xyz
            ax = el.find("axis")
            axis = np.array([float(v) for v in str(ax.get("xyz", "1 0 0") if ax is not None else "1 0 0").split()])
            kind = str(el.get("type", "fixed"))
            chain.append(_ChainJoint(T, axis, kind))
            parent = el.find("parent")
            if parent is None:
                break
            link = str(parent.get("link"))
        if not chain:
            raise SimError(f"{urdf}: no joint chain leads to link {tip!r}")
        self.joints = tuple(reversed(chain))
        self.n_moving = sum(1 for j in self.joints if j.kind != "fixed")
        # merge fixed transforms: T(q) = P0 M(q0) P1 M(q1) ... P_n, with P_k constant
        self._pre: list[np.ndarray] = []
        self._axes: list[np.ndarray] = []
        self._kinds: list[str] = []
        acc = np.eye(4)
        for j in self.joints:
            acc = acc @ j.origin
            if j.kind != "fixed":
                self._pre.append(acc)
                self._axes.append(j.axis / np.linalg.norm(j.axis))
                self._kinds.append(j.kind)
                acc = np.eye(4)
        self._post = acc
        self._axis_arr = np.array(self._axes)
        self._rev = np.array([kd != "prismatic" for kd in self._kinds])
        # all joints revolute about their local z (the Panda): a pure-Python path is much faster
        self._z_only = all(k == "revolute" for k in self._kinds) and all(
            abs(a[0]) < 1e-12 and abs(a[1]) < 1e-12 and abs(a[2] - 1.0) < 1e-12 for a in self._axes)
        self._pre_py = [(m[:3, :3].tolist(), m[:3, 3].tolist()) for m in self._pre]
        self._post_py = (self._post[:3, :3].tolist(), self._post[:3, 3].tolist())

    def _motion(self, k: int, v: float) -> np.ndarray:
        if self._kinds[k] == "prismatic":
            M = np.eye(4)
            M[:3, 3] = self._axes[k] * v
            return M
        x, y, z = self._axes[k]
        c, s = math.cos(v), math.sin(v)
        if x == 0.0 and y == 0.0:  # the common case: rotation about the joint's z axis
            sz = s * z
            return np.array([[c, -sz, 0.0, 0.0], [sz, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
        M = np.eye(4)
        M[:3, :3] = _axis_angle(self._axes[k], v)
        return M

    def fk(self, q: np.ndarray | tuple[float, ...]) -> np.ndarray:
        """The 4x4 pose of the tip for the moving joints' values `q` (in chain order)."""
        if len(q) != self.n_moving:
            raise ValueError(f"q: expected {self.n_moving} joint values, got {len(q)}")
        T = self._pre[0] @ self._motion(0, float(q[0]))
        for k in range(1, self.n_moving):
            T = T @ self._pre[k] @ self._motion(k, float(q[k]))
        return T @ self._post

    def _jacobian_z(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`jacobian` for chains of z-axis revolute joints, in plain floats (no small-array overhead)."""
        R = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        t = [0.0, 0.0, 0.0]
        axes, origins = [], []
        for k in range(self.n_moving):
            Rp, tp = self._pre_py[k]
            t = [t[i] + R[i][0] * tp[0] + R[i][1] * tp[1] + R[i][2] * tp[2] for i in range(3)]
            R = [[R[i][0] * Rp[0][j] + R[i][1] * Rp[1][j] + R[i][2] * Rp[2][j] for j in range(3)] for i in range(3)]
            axes.append((R[0][2], R[1][2], R[2][2]))
            origins.append(t)
            c, s = math.cos(q[k]), math.sin(q[k])
            R = [[r[0] * c + r[1] * s, -r[0] * s + r[1] * c, r[2]] for r in R]
        Rp, tp = self._post_py
        t = [t[i] + R[i][0] * tp[0] + R[i][1] * tp[1] + R[i][2] * tp[2] for i in range(3)]
        R = [[R[i][0] * Rp[0][j] + R[i][1] * Rp[1][j] + R[i][2] * Rp[2][j] for j in range(3)] for i in range(3)]
        cols = []
        for (ax, ay, az), o in zip(axes, origins, strict=True):
            dx, dy, dz = t[0] - o[0], t[1] - o[1], t[2] - o[2]
            cols.append((ay * dz - az * dy, az * dx - ax * dz, ax * dy - ay * dx, ax, ay, az))
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = t
        return T, np.array(cols).T

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip pose and the 6 x n geometric Jacobian (linear rows first) of the chain."""
        if self._z_only:
            return self._jacobian_z(q)
        n = self.n_moving
        R = np.empty((n, 3, 3))
        o = np.empty((n, 3))
        T = np.eye(4)
        for k in range(n):
            T = T @ self._pre[k]
            R[k] = T[:3, :3]
            o[k] = T[:3, 3]
            T = T @ self._motion(k, float(q[k]))
        T = T @ self._post
        axes = np.einsum("kij,kj->ki", R, self._axis_arr)
        d = T[:3, 3] - o
        ax, ay, az = axes[:, 0], axes[:, 1], axes[:, 2]
        J = np.empty((6, n))
        J[0] = ay * d[:, 2] - az * d[:, 1]
        J[1] = az * d[:, 0] - ax * d[:, 2]
        J[2] = ax * d[:, 1] - ay * d[:, 0]
        J[3:] = axes.T
        if not self._rev.all():
            J[:3, ~self._rev] = axes[~self._rev].T
            J[3:, ~self._rev] = 0.0
        return T, J


def down_quat(yaw: float) -> tuple[float, float, float, float]:
    """Tool orientation pointing straight down with the fingers closing along world angle `yaw`."""
    q = pb.getQuaternionFromEuler((math.pi, 0.0, yaw + math.pi / 2))
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def down_matrix(yaw: float) -> np.ndarray:
    """Rotation matrix of `down_quat(yaw)`: tool z down, tool y along (cos yaw, sin yaw)."""
    a = yaw + math.pi / 2
    ca, sa = math.cos(a), math.sin(a)
    rz = np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    rx = np.diag([1.0, -1.0, -1.0])
    return rz @ rx


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """The angle (rad) of the rotation taking Ra to Rb."""
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return float(math.acos(max(-1.0, min(1.0, c))))


def _rot_error(R: np.ndarray, Rt: np.ndarray) -> np.ndarray:
    """Orientation error vector (world frame) from R to Rt, small-angle form."""
    E = Rt @ R.T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


class Path3:
    """A tool path from `a` to `b`: a straight line, or an arc around the base's z axis."""

    def __init__(self, a: np.ndarray, b: np.ndarray, arc: bool) -> None:
        self.a, self.b = a, b
        ra, rb = math.hypot(a[0], a[1]), math.hypot(b[0], b[1])
        self.arc = bool(arc and ra > 1e-3 and rb > 1e-3)
        if self.arc:
            self.r0, self.r1 = ra, rb
            self.t0 = math.atan2(a[1], a[0])
            self.dt = _wrap(math.atan2(b[1], b[0]) - self.t0)

    def at(self, s: float) -> np.ndarray:
        """The point at path parameter s in [0, 1]."""
        if not self.arc:
            return self.a + s * (self.b - self.a)
        r = self.r0 + s * (self.r1 - self.r0)
        t = self.t0 + s * self.dt
        return np.array([r * math.cos(t), r * math.sin(t), self.a[2] + s * (self.b[2] - self.a[2])])

    def length(self, pieces: int = 16) -> float:
        """The path length (the arc measured as a polyline)."""
        if not self.arc:
            return float(np.linalg.norm(self.b - self.a))
        pts = np.array([self.at(k / pieces) for k in range(pieces + 1)])
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


# --- the arm ---------------------------------------------------------------------


class Arm:
    """A Panda fixed at the world origin, driven by position-controlled motors."""

    def __init__(self, world: World, params: ArmParams | None = None) -> None:
        self.world = world
        self.params = params or ArmParams()
        self.client = world.client
        self.body = world.load_urdf(PANDA_URDF, (0.0, 0.0, world.config.table_height), fixed=True)
        infos = joint_infos(self.client, self.body)
        self.joints: tuple[JointInfo, ...] = infos
        movable = [j for j in infos if j.movable]
        self.movable = tuple(j.index for j in movable)  # the order of IK argument and answer lists
        names = {j.name: j for j in infos}
        self.fingers = tuple(names[n].index for n in FINGER_JOINTS)
        self.arm_joints = tuple(j.index for j in movable if j.index not in self.fingers)
        if len(self.arm_joints) != 7:
            raise SimError(f"{PANDA_URDF}: expected 7 arm joints, found {len(self.arm_joints)}")
        tool = [j for j in infos if j.link_name == TOOL_LINK]
        if not tool:
            raise SimError(f"{PANDA_URDF}: no link named {TOOL_LINK!r}")
        self.tool_link = tool[0].index
        m = self.params.joint_margin
        self.lower = np.array([names_lim[0] for names_lim in self._limits(movable)]) + m
        self.upper = np.array([names_lim[1] for names_lim in self._limits(movable)]) - m
        self.ranges = self.upper - self.lower
        self.rest = np.array(list(HOME_Q) + [0.04, 0.04])
        if not (len(self.lower) == len(self.upper) == len(self.rest) == len(self.movable)):
            raise SimError("IK argument lists do not match the number of movable joints")
        self.arm_forces = [infos[j].max_force * self.params.arm_force_scale for j in self.arm_joints]
        self.chain = Chain(Path(pybullet_data.getDataPath()) / PANDA_URDF, TOOL_LINK)
        self._q_arm_idx = [self.movable.index(j) for j in self.arm_joints]
        self._setup_gripper()
        self.reset(HOME_Q, MAX_FINGER_WIDTH)

    @staticmethod
    def _limits(movable: list[JointInfo]) -> list[tuple[float, float]]:
        return [(j.lower, j.upper) for j in movable]

    # --- setup ---------------------------------------------------------------
    def _setup_gripper(self) -> None:
        c, b, p = self.client, self.body, self.params
        gear = pb.createConstraint(
            b, self.fingers[0], b, self.fingers[1], pb.JOINT_GEAR, (1, 0, 0), (0, 0, 0), (0, 0, 0),
            physicsClientId=c,
        )
        pb.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=p.gear_force, physicsClientId=c)
        self.gear = gear
        for f in self.fingers:
            pb.changeDynamics(
                b, f, lateralFriction=p.finger_friction, spinningFriction=p.finger_spinning_friction,
                rollingFriction=p.finger_rolling_friction, frictionAnchor=int(p.finger_friction_anchor),
                contactStiffness=p.finger_stiffness, contactDamping=p.finger_damping, physicsClientId=c,
            )

    def reset(self, q_arm: tuple[float, ...], width: float) -> None:
        """Place the arm kinematically at `q_arm` with finger gap `width` (only before objects are touched)."""
        if len(q_arm) != 7:
            raise ValueError(f"q_arm: expected 7 joint values, got {len(q_arm)}")
        for j, v in zip(self.arm_joints, q_arm, strict=True):
            pb.resetJointState(self.body, j, v, 0.0, physicsClientId=self.client)
        for f in self.fingers:
            pb.resetJointState(self.body, f, width / 2, 0.0, physicsClientId=self.client)
        self.q_cmd = np.asarray(q_arm, dtype=float)
        self.yaw = self.tool_yaw()
        # pointing down, q7 - q1 + yaw stays about this along any continuous motion (see `equivalent_yaw`)
        self._yaw_const = float(self.q_cmd[6] - self.q_cmd[0] + self.yaw)
        self._command_arm(self.q_cmd)
        self._command_fingers(width / 2, self.params.finger_force)

    # --- state ---------------------------------------------------------------
    def q(self) -> np.ndarray:
        """Current positions of the 7 arm joints."""
        return np.array([s.position for s in joint_states(self.client, self.body, self.arm_joints)])

    def tool_pose(self) -> Pose:
        """The tool frame (between the finger pads) in the world frame."""
        return link_state(self.client, self.body, self.tool_link).frame

    def tool_yaw(self) -> float:
        """The world angle of the fingers' closing direction (mod pi)."""
        R = np.array(pb.getMatrixFromQuaternion(self.tool_pose().orn)).reshape(3, 3)
        return float(math.atan2(R[1, 1], R[0, 1]))

    def tool_pos(self) -> np.ndarray:
        """The tool point in the world frame (a cheaper `tool_pose().pos`)."""
        r = pb.getLinkState(self.body, self.tool_link, computeForwardKinematics=1, physicsClientId=self.client)
        return np.array(r[4])

    def finger_gap(self) -> float:
        """Distance between the finger pads (sum of the two finger joint positions)."""
        return float(sum(s.position for s in joint_states(self.client, self.body, self.fingers)))

    # --- kinematics ----------------------------------------------------------
    def fk(self, q_arm: np.ndarray | tuple[float, ...]) -> np.ndarray:
        """4x4 tool pose for arm joint values `q_arm`, from the URDF chain (independent of PyBullet)."""
        return self.chain.fk(q_arm)

    def ik(self, pos: tuple[float, float, float], yaw: float, seed: np.ndarray | None = None) -> IKResult:
        """Arm joints that put the tool at `pos` pointing down with closing angle `yaw`, FK-checked.

        Damped least squares on the URDF chain, clamped to the joint limits. With a `seed` (a
        nearby solution) it starts there; otherwise from a posture facing the target, then from
        the current state, then from PyBullet's null-space IK (whose answer is never trusted unchecked).
        """
        p = self.params
        Rt = down_matrix(yaw)
        target = np.asarray(pos, dtype=float)
        best: tuple[np.ndarray, float, float] | None = None
        for q0 in self._seeds(target, yaw, seed):
            q, perr, oerr = self._refine(q0, target, Rt, p.refine_iterations if seed is not None else p.ik_iterations)
            if best is None or perr + 0.05 * oerr < best[1] + 0.05 * best[2]:
                best = (q, perr, oerr)
            if perr <= p.ik_tol and oerr <= p.ik_orn_tol:
                break
        assert best is not None
        q, perr, oerr = best
        ok = perr <= p.ik_tol and oerr <= p.ik_orn_tol
        return IKResult(tuple(float(v) for v in q), perr, oerr, ok)

    def _seeds(self, target: np.ndarray, yaw: float, seed: np.ndarray | None) -> Iterator[np.ndarray]:
        """Starting postures for IK, most promising first (a generator: later ones cost only when needed)."""
        if seed is not None:
            yield np.asarray(seed, dtype=float)
        az = math.atan2(target[1], target[0])
        facing = np.array(HOME_Q)
        facing[0] = az
        facing[6] = _wrap(az - yaw - math.pi / 4)
        yield np.clip(facing, self.lower[:7], self.upper[:7])
        yield self.q()
        sol = pb.calculateInverseKinematics(
            self.body, self.tool_link, target.tolist(), list(down_quat(yaw)),
            lowerLimits=self.lower.tolist(), upperLimits=self.upper.tolist(),
            jointRanges=self.ranges.tolist(), restPoses=self.rest.tolist(),
            maxNumIterations=100, residualThreshold=1e-6, physicsClientId=self.client,
        )
        yield np.clip(np.asarray(sol, dtype=float)[self._q_arm_idx], self.lower[:7], self.upper[:7])

    def _refine(
        self, q: np.ndarray, target: np.ndarray, Rt: np.ndarray, iterations: int
    ) -> tuple[np.ndarray, float, float]:
        """Damped least-squares steps on the URDF chain, clamped to the joint limits."""
        lo, hi = self.lower[:7], self.upper[:7]
        lam2 = 1e-6
        # first a null-space step toward a posture facing the target, so that the redundant
        # elbow does not drift from line to line; it leaves the tool pose unchanged to first order
        rest = np.array(HOME_Q)
        rest[0] = math.atan2(target[1], target[0])
        rest[6] = q[6]
        _, J = self.chain.jacobian(q)
        Jp = J.T @ np.linalg.inv(J @ J.T + lam2 * np.eye(6))
        q = np.clip(q + self.params.posture_gain * (np.eye(7) - Jp @ J) @ (rest - q), lo, hi)
        best_err = math.inf
        best = q
        for _ in range(iterations + 1):
            T, J = self.chain.jacobian(q)
            e = np.r_[target - T[:3, 3], _rot_error(T[:3, :3], Rt)]
            err = float(np.linalg.norm(e[:3])) + 0.05 * float(np.linalg.norm(e[3:]))
            if err < best_err:
                best, best_err = q, err
            if err < 1e-5:
                break
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e)
            q = np.clip(q + dq, lo, hi)
        T = self.chain.fk(best)
        return best, float(np.linalg.norm(T[:3, 3] - target)), rotation_angle(T[:3, :3], Rt)

    # --- motors --------------------------------------------------------------
    def _command_arm(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        p = self.params
        pb.setJointMotorControlArray(
            self.body, list(self.arm_joints), pb.POSITION_CONTROL,
            targetPositions=q.tolist(),
            targetVelocities=(np.zeros(7) if qd is None else qd).tolist(),
            forces=self.arm_forces,
            positionGains=[p.position_gain] * 7, velocityGains=[p.velocity_gain] * 7,
            physicsClientId=self.client,
        )

    def _command_fingers(self, target: float, force: float) -> None:
        for f in self.fingers:
            pb.setJointMotorControl2(
                self.body, f, pb.POSITION_CONTROL, targetPosition=target, force=force,
                maxVelocity=self.params.finger_speed, physicsClientId=self.client,
            )

    # --- motions -------------------------------------------------------------
    def plan_line(
        self, pos: tuple[float, float, float], yaw: float | None = None, arc: bool = False
    ) -> tuple[np.ndarray, Path3, float, float, int, float]:
        """IK along the tool path from the commanded pose to `pos`/`yaw`; nothing moves.

        The path is a straight line, or with `arc` an arc around the arm's base (radius, bearing
        and height interpolated linearly), which keeps the tool out of the awkward region next
        to the base. Returns the joint waypoints (uniform in the path parameter), the path, its
        length, the final yaw, the number of failed IK solves and the worst IK error.
        """
        p = self.params
        yaw1 = self.yaw if yaw is None else self.equivalent_yaw(yaw, pos)
        path = Path3(self.fk(self.q_cmd)[:3, 3], np.asarray(pos, dtype=float), arc)
        dist = path.length()
        n = int(min(p.max_waypoints, max(1, math.ceil(max(dist / p.waypoint_spacing,
                                                               abs(yaw1 - self.yaw) / p.waypoint_turn)))))
        for _ in range(3):  # where the joints move fast for little tool motion, use more waypoints
            qs = [self.q_cmd]
            fails, max_err = 0, 0.0
            for k in range(1, n + 1):
                s = k / n
                wp = path.at(s)
                r = self.ik((float(wp[0]), float(wp[1]), float(wp[2])), self.yaw + s * (yaw1 - self.yaw),
                            seed=qs[-1])
                max_err = max(max_err, r.pos_error)
                if not r.ok:
                    fails += 1
                qs.append(np.asarray(r.q))
            jump = float(np.abs(np.diff(np.array(qs), axis=0)).max())
            if jump <= p.max_joint_step or n >= p.max_waypoints:
                break
            n = int(min(p.max_waypoints, math.ceil(n * jump / p.max_joint_step * 1.2)))
        if jump > 2.5 * p.max_joint_step:
            fails += 1  # a jump between IK branches: moving would sweep the tool off its path
        return np.array(qs), path, dist, yaw1, fails, max_err

    def move_line(
        self, pos: tuple[float, float, float], yaw: float | None = None, speed: float = 0.5,
        settle: bool = True, arc: bool = False, stop_lag: float | None = None,
    ) -> MoveResult:
        """Move the tool to `pos` (turning to closing angle `yaw`) along a line or an arc (see `plan_line`).

        `speed` is the mean tool speed in m/s along a smooth (cosine) profile; the joint targets
        are interpolated between IK waypoints every physics step. Waypoints, motion steps and the
        final settle are all bounded; nothing moves when an IK waypoint fails. `stop_lag` (m): a guarded
        move, which stops where the tool falls this far behind its commanded point along the direction of
        travel (it met something; the joints hold where they are and the result is not reached). Sideways
        deviation does not count: far from the base a free lowering drifts by up to 3 cm and still arrives.
        """
        if not speed > 0:
            raise ValueError(f"speed: expected a positive speed in m/s, got {speed!r}")
        p = self.params
        goal = np.asarray(pos, dtype=float)
        qs, path, dist, yaw1, fails, max_err = self.plan_line(pos, yaw, arc)
        if fails:
            err = float(np.linalg.norm(self.tool_pos() - goal))
            return MoveResult(False, 0, err, fails, max_err)
        duration = max(dist / speed, abs(yaw1 - self.yaw) / p.turn_speed)
        r = self._follow(qs, path.at, goal, duration, settle, stop_lag)
        self.yaw = yaw1
        return MoveResult(r.reached, r.steps, r.pos_error, 0, max_err, r.max_deviation)

    def _follow(self, qs: np.ndarray, at: Callable[[float], np.ndarray], goal: np.ndarray, duration: float,
                settle: bool, stop_lag: float | None = None) -> MoveResult:
        """Drive the joints through the waypoints `qs` on a cosine profile lasting at least `duration` (longer
        when a joint would move faster than `joint_speed`), sampling the tool's deviation from `at(s)`; with
        `stop_lag`, hold still once the tool lags its commanded point by more than that along the chord."""
        p, w = self.params, self.world
        dt = w.config.time_step
        joint_travel = float(np.abs(np.diff(qs, axis=0)).sum(axis=0).max())
        duration = max(duration, joint_travel / p.joint_speed, p.min_move_time)
        n_steps = int(min(p.max_move_steps, math.ceil(duration / dt)))
        m = len(qs) - 1
        steps = 0
        dev = 0.0
        chord = at(1.0) - at(0.0)
        ahead = chord / max(float(np.linalg.norm(chord)), 1e-12)
        for k in range(1, n_steps + 1):
            t = k / n_steps
            s = 0.5 - 0.5 * math.cos(math.pi * t)
            ds = 0.5 * math.pi * math.sin(math.pi * t) / (n_steps * dt)
            x = s * m
            i = min(int(x), m - 1)
            f = x - i
            q = qs[i] + f * (qs[i + 1] - qs[i])
            qd = (qs[i + 1] - qs[i]) * m * ds
            self._command_arm(q, qd)
            w.step(1)
            steps += 1
            sample = k % p.check_every == 0
            if sample or stop_lag is not None:  # a guarded move looks at every step
                off = self.tool_pos() - at(s)
                if sample:
                    dev = max(dev, float(np.linalg.norm(off)))
                if stop_lag is not None and -float(off @ ahead) > stop_lag:
                    self.q_cmd = self.q()
                    self._command_arm(self.q_cmd)
                    w.step(p.check_every)  # the joints come to rest at the posture held
                    steps += p.check_every
                    return MoveResult(False, steps, float(np.linalg.norm(self.tool_pos() - goal)), 0, 0.0, dev)
        self.q_cmd = qs[-1]
        self._command_arm(self.q_cmd)
        err = float(np.linalg.norm(self.tool_pos() - goal))
        if settle:
            for _ in range(p.settle_steps):
                if err <= p.settle_tol:
                    break
                w.step(1)
                steps += 1
                err = float(np.linalg.norm(self.tool_pos() - goal))
        return MoveResult(err <= p.reach_tol, steps, err, 0, 0.0, max(dev, err))

    def move_pose(self, pos: tuple[float, float, float], R: np.ndarray, speed: float = 0.3,
                  settle: bool = True) -> MoveResult:
        """Move the tool along a straight line to `pos` with any orientation `R` (3x3, tool frame in the world),
        turning at an even rate about one axis: the tilted wrist that stands a lying object up.

        Nothing moves when an IK waypoint fails (as `move_line`); afterwards `yaw` is the closing angle of the
        pose reached (meaningful again once the tool points down)."""
        if not speed > 0:
            raise ValueError(f"speed: expected a positive speed in m/s, got {speed!r}")
        p = self.params
        goal = np.asarray(pos, dtype=float)
        T0 = self.fk(self.q_cmd)
        a, R0 = T0[:3, 3], T0[:3, :3]
        Rt = np.asarray(R, dtype=float)
        turn = rotation_angle(R0, Rt)
        axis = _rot_axis(R0.T @ Rt)
        dist = float(np.linalg.norm(goal - a))
        n = int(min(p.max_waypoints, max(1, math.ceil(max(dist / p.waypoint_spacing, turn / p.waypoint_turn)))))
        qs = [self.q_cmd]
        fails, max_err = 0, 0.0
        for k in range(1, n + 1):
            s = k / n
            Rk = R0 @ _axis_angle(axis, s * turn)
            q, perr, oerr = self._refine(qs[-1], a + s * (goal - a), Rk, p.ik_iterations)
            max_err = max(max_err, perr)
            if perr > p.ik_tol or oerr > p.ik_orn_tol:
                fails += 1
            qs.append(q)
        if fails or float(np.abs(np.diff(np.array(qs), axis=0)).max()) > 2.5 * p.max_joint_step:
            return MoveResult(False, 0, float(np.linalg.norm(self.tool_pos() - goal)), max(fails, 1), max_err)
        r = self._follow(np.array(qs), lambda s: a + s * (goal - a), goal, max(dist / speed, turn / p.turn_speed),
                         settle)
        self._sync_yaw()
        return MoveResult(r.reached, r.steps, r.pos_error, 0, max_err, r.max_deviation)

    def move_joints(self, q: np.ndarray | tuple[float, ...]) -> MoveResult:
        """Move the 7 arm joints straight (in joint space) to `q` at the joints' speed, e.g. from a hand pointing
        down to a tilted one; the tool's path is whatever the joints make of it."""
        q0 = self.q_cmd.copy()
        qt = np.clip(np.asarray(q, dtype=float), self.lower[:7], self.upper[:7])
        n = max(2, int(math.ceil(float(np.abs(qt - q0).max()) / (0.5 * self.params.max_joint_step))))
        qs = np.array([q0 + (k / n) * (qt - q0) for k in range(n + 1)])
        r = self._follow(qs, lambda s: self.fk(q0 + s * (qt - q0))[:3, 3], self.fk(qt)[:3, 3], 0.0, True)
        self._sync_yaw()
        return r

    def _sync_yaw(self) -> None:
        """After a motion that did not track the closing angle (joint space, a tilted hand): the angle of the
        pose reached, unwrapped to agree with the wrist as lines keep it."""
        y = self.tool_yaw()
        k = round((self._yaw_const - (self.q_cmd[6] - self.q_cmd[0] + y)) / (2 * math.pi))
        self.yaw = y + 2 * math.pi * k

    def joint_path_low(self, q: np.ndarray | tuple[float, ...], samples: int = 24) -> float:
        """The lowest height a straight joint-space move to `q` takes the tool point, the hand behind it (10 cm up
        the tool axis, and 10 cm either way along the closing direction there) and the ends of an object held
        across the closing direction (5 cm along the tool's x axis), by forward kinematics: what `move_joints`
        would sweep, checked before it moves."""
        q0 = self.q_cmd
        qt = np.asarray(q, dtype=float)
        offsets = np.array([[0, 0, 0], [0, 0, -0.1], [0, 0.1, -0.1], [0, -0.1, -0.1], [0.05, 0, 0], [-0.05, 0, 0]])
        low = math.inf
        for k in range(samples + 1):
            T = self.fk(q0 + (k / samples) * (qt - q0))
            pts = T[:3, 3] + offsets @ T[:3, :3].T
            low = min(low, float(pts[:, 2].min()))
        return low

    def ik_pose(self, pos: tuple[float, float, float], R: np.ndarray, tries: int = 40) -> IKResult:
        """Arm joints for any tool pose (`pos`, rotation `R`), FK-checked, the answer nearest the current joints:
        started from them and from `tries` postures scattered about them in a fixed order (the same answer every
        run)."""
        p = self.params
        target = np.asarray(pos, dtype=float)
        Rt = np.asarray(R, dtype=float)
        rng = np.random.default_rng(0)
        lo, hi = self.lower[:7], self.upper[:7]
        seeds = [self.q_cmd] + [np.clip(self.q_cmd + rng.normal(0.0, IK_SCATTER, 7), lo, hi) for _ in range(tries)]
        best: tuple[np.ndarray, float, float] | None = None
        for q0 in seeds:
            q, perr, oerr = self._refine(q0, target, Rt, 2 * p.ik_iterations)
            ok = perr <= p.ik_tol and oerr <= p.ik_orn_tol
            if ok and (best is None or np.abs(q - self.q_cmd).max() < np.abs(best[0] - self.q_cmd).max()):
                best = (q, perr, oerr)
        if best is None:
            return IKResult(tuple(float(v) for v in self.q_cmd), math.inf, math.inf, False)
        q, perr, oerr = best
        return IKResult(tuple(float(v) for v in q), perr, oerr, True)

    def equivalent_yaw(self, yaw: float, pos: tuple[float, float, float]) -> float:
        """Of the equivalent closing angles yaw + k pi (the grip is symmetric) the one nearest the current
        yaw that keeps the wrist joint inside its limits (with a margin) at `pos`; an unwrapped value."""
        # pointing down, the wrist angle follows q7 ~ q1 - yaw + const along any continuous motion
        const = float(self.q_cmd[6] - self.q_cmd[0] + self.yaw)
        q1 = math.atan2(pos[1], pos[0])
        lo, hi = self.lower[6] + self.params.wrist_margin, self.upper[6] - self.params.wrist_margin
        base = yaw + math.pi * round((self.yaw - yaw) / math.pi)
        cands = sorted((base + k * math.pi for k in range(-3, 4)), key=lambda c: abs(c - self.yaw))
        for c in cands:
            if lo <= q1 - c + const <= hi:
                return c
        mid = 0.5 * (lo + hi)
        return min(cands, key=lambda c: abs(q1 - c + const - mid))

    def open_now(self) -> None:
        """Open the fingers fully at once, anchors off, without waiting (what a failing gripper does)."""
        self._set_anchor(False)
        self._command_fingers(MAX_FINGER_WIDTH / 2, self.params.finger_force)

    def set_fingers(self, width: float, force: float | None = None) -> None:
        """Command a finger gap without waiting (the fingers move during the next motion)."""
        if not (0.0 <= width <= MAX_FINGER_WIDTH):
            raise ValueError(f"width: expected 0..{MAX_FINGER_WIDTH} m, got {width!r}")
        self._command_fingers(width / 2, self.params.finger_force if force is None else force)

    def grip(self, width: float, force: float | None = None, min_steps: int = 0,
             anchor: bool | None = None) -> GripResult:
        """Drive both fingers toward a gap of `width` with force-limited motors; stop when they rest.

        `anchor` switches the pads' friction anchors (None: on when closing if `anchor_while_holding`)."""
        if not (0.0 <= width <= MAX_FINGER_WIDTH):
            raise ValueError(f"width: expected 0..{MAX_FINGER_WIDTH} m, got {width!r}")
        p = self.params
        gap = self.finger_gap()
        if anchor is not None:
            self._set_anchor(anchor)
        elif p.anchor_while_holding:
            self._set_anchor(width < gap)
        opening = width > gap + 1e-4
        if opening and p.release_unstick_steps:
            # anchored contact points survive the anchor switch and act like glue on the pad: let the pads
            # pass through nothing for a few steps so those stale contacts are dropped, then collide again
            self._pad_collisions(False)
        self._command_fingers(width / 2, p.finger_force if force is None else force)
        steps = 0
        still = 0
        for _ in range(p.grip_steps):
            self.world.step(1)
            steps += 1
            if opening and steps == p.release_unstick_steps:
                self._pad_collisions(True)
            g = self.finger_gap()
            still = still + 1 if abs(g - gap) < 2e-5 else 0
            gap = g
            if steps >= min_steps and (abs(gap - width) < 5e-4 or still >= 4):
                break
        return GripResult(gap, steps)

    def _set_anchor(self, on: bool) -> None:
        """Friction anchors on the pads: on while closing and holding (no creep), off when letting go
        (an anchored face-to-face contact can otherwise keep the pads locked on the object)."""
        for f in self.fingers:
            pb.changeDynamics(self.body, f, frictionAnchor=int(on), physicsClientId=self.client)

    def _pad_collisions(self, on: bool) -> None:
        """Switch the finger links' collisions with everything on or off (only the arm's own links)."""
        for f in self.fingers:
            pb.setCollisionFilterGroupMask(self.body, f, 1, -1 if on else 0, physicsClientId=self.client)

    def hold(self, steps: int) -> None:
        """Keep the current motor targets for `steps` physics steps."""
        self.world.step(steps)


def _rot_axis(R: np.ndarray) -> np.ndarray:
    """The unit axis of a rotation matrix (any unit vector for the identity)."""
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    n = float(np.linalg.norm(v))
    if n > 1e-9:
        return v / n
    if np.trace(R) > 0:  # no turn at all
        return np.array([0.0, 0.0, 1.0])
    # a half turn: the axis is the column of R + I with the largest norm
    M = R + np.eye(3)
    c = M[:, int(np.argmax(np.linalg.norm(M, axis=0)))]
    return c / np.linalg.norm(c)


def _wrap(a: float) -> float:
    """An angle wrapped into [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi
