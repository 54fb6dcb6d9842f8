"""A scene spec loaded into a world: the bodies, their true poses (ground truth), and test set-up helpers.

`build(world, spec)` loads the table, the fixtures and the objects; jointed fixtures (the belt) are held
still by a velocity motor until something drives them (`arrange.sim.belt`). Ground truth read here feeds
verification and tests only, never a plan.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from arrange.scenes.common import initial_position, slot_holders
from arrange.scenes.spec import ObjectKind, ObjectPose, SceneSpec
from arrange.sim.bullet import pb
from arrange.sim.world import World

# Load objects with the inertia written in their URDF (PyBullet would otherwise estimate it from
# the collision shapes) and with true cylinders (otherwise cylinders become hulls with a 1 mm margin).
LOAD_FLAGS = pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_IMPLICIT_CYLINDER
HOLD_FORCE = 2000.0  # N, the motor holding a jointed fixture still: far above what objects' friction can push


@dataclass(frozen=True)
class BuiltScene:
    """A spec loaded into a world: body ids of the objects (in spec order) and of the fixtures.

    `joints` maps a fixture name to the index of its one moving joint (the belt), if any. Body ids stay on
    the simulator side (sim, execute, verify).
    """

    spec: SceneSpec
    object_ids: tuple[int, ...]
    fixture_ids: Mapping[str, int]
    joints: Mapping[str, int] = field(default_factory=dict)


def load_object(world: World, kind: ObjectKind, pos: Sequence[float], yaw: float = 0.0) -> int:
    """Load one object of `kind` with its base centre at `pos` and the given yaw; returns the body id."""
    orn = pb.getQuaternionFromEuler((0.0, 0.0, yaw))
    return world.load_urdf(kind.urdf, (float(pos[0]), float(pos[1]), float(pos[2])), orn, flags=LOAD_FLAGS)


def build(world: World, spec: SceneSpec) -> BuiltScene:
    """Load the table, the fixtures and the objects of a spec (objects with their URDF inertia); a fixture's
    moving joint is held still."""
    world.add_table()
    fixture_ids: dict[str, int] = {}
    joints: dict[str, int] = {}
    c = world.client
    for fx in spec.fixtures:
        orn = pb.getQuaternionFromEuler((0.0, 0.0, fx.yaw))
        body = world.load_urdf(fx.urdf, fx.pos, orn, fixed=fx.fixed)
        fixture_ids[fx.name] = body
        for j in range(pb.getNumJoints(body, physicsClientId=c)):
            if pb.getJointInfo(body, j, physicsClientId=c)[2] != pb.JOINT_FIXED:
                joints[fx.name] = j
                pb.setJointMotorControl2(body, j, pb.VELOCITY_CONTROL, targetVelocity=0.0, force=HOLD_FORCE,
                                         physicsClientId=c)
    ids = [load_object(world, spec.kinds[ob.type], initial_position(spec, k), ob.yaw)
           for k, ob in enumerate(spec.objects)]
    return BuiltScene(spec=spec, object_ids=tuple(ids), fixture_ids=fixture_ids, joints=joints)


# --- ground truth (verification and tests only) -----------------------------------------------------


def body_base_pose(world: World, body: int) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """The pose of a body's URDF link frame (PyBullet reports the centre of mass frame)."""
    c = world.client
    com_pos, com_orn = pb.getBasePositionAndOrientation(body, physicsClientId=c)
    info = pb.getDynamicsInfo(body, -1, physicsClientId=c)
    inv_pos, inv_orn = pb.invertTransform(info[3], info[4])
    pos, orn = pb.multiplyTransforms(com_pos, com_orn, inv_pos, inv_orn)
    return (float(pos[0]), float(pos[1]), float(pos[2])), tuple(float(q) for q in orn)  # type: ignore[return-value]


def pose_of(pos: tuple[float, float, float], orn: tuple[float, float, float, float],
            kind: ObjectKind | None = None) -> ObjectPose:
    """Yaw and tilt (angle between the body's z axis and the world's) of a pose; with `kind`, of the equivalent
    resting pose nearest upright (see `ObjectKind.rest_axes`): its tilt, and the centre of the face it rests on."""
    m = pb.getMatrixFromQuaternion(orn)
    yaw = math.atan2(float(m[3]), float(m[0]))
    if kind is None or len(kind.rest_axes) == 1:
        return ObjectPose(pos=pos, orn=orn, yaw=yaw, tilt=math.acos(max(-1.0, min(1.0, float(m[8])))))
    rot = [[float(m[3 * r + c]) for c in range(3)] for r in range(3)]

    def to_world(a: tuple[float, float, float]) -> tuple[float, ...]:
        return tuple(sum(rot[r][c] * a[c] for c in range(3)) for r in range(3))

    up = max((to_world(a) for a in kind.rest_axes), key=lambda w: w[2])
    half = 0.5 * kind.height  # a cube's side axes have the same half extent
    axis = to_world((0.0, 0.0, 1.0))
    centre = [pos[r] + half * axis[r] for r in range(3)]
    base = (centre[0] - half * up[0], centre[1] - half * up[1], centre[2] - half * up[2])
    return ObjectPose(pos=base, orn=orn, yaw=yaw, tilt=math.acos(max(-1.0, min(1.0, up[2]))))


def object_poses(world: World, built: BuiltScene) -> tuple[ObjectPose, ...]:
    """True pose of every object, in spec order."""
    return tuple(pose_of(*body_base_pose(world, b), built.spec.kinds[ob.type])
                 for b, ob in zip(built.object_ids, built.spec.objects, strict=True))


def slot_contents(world: World, built: BuiltScene) -> dict[str, int | None]:
    """For each slot name the index of the object standing upright in it, or None."""
    return slot_holders(object_poses(world, built), built.spec.slots)


def max_speed(world: World, built: BuiltScene) -> float:
    """The largest linear speed (m/s) of any object."""
    best = 0.0
    for b in built.object_ids:
        v, _ = pb.getBaseVelocity(b, physicsClientId=world.client)
        best = max(best, math.sqrt(sum(c * c for c in v)))
    return best


def reset_object(world: World, body: int, pos: Sequence[float], yaw: float = 0.0) -> None:
    """Put a body's base centre at `pos` with the given yaw, at rest (test and benchmark set-up, disturbances)."""
    c = world.client
    orn = pb.getQuaternionFromEuler((0.0, 0.0, yaw))
    info = pb.getDynamicsInfo(body, -1, physicsClientId=c)
    com, com_orn = pb.multiplyTransforms([float(v) for v in pos[:3]], orn, info[3], info[4])
    pb.resetBasePositionAndOrientation(body, com, com_orn, physicsClientId=c)
    pb.resetBaseVelocity(body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=c)
