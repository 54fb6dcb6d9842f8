"""Final state against target: the perception verdict (from the rendered frame) and the ground-truth verdict.

The scene's task reads each side and names the differences; this module takes the simulator's true poses
(allowed here, and only here, outside sim/ and execute) so that a report carries a check that does not
trust our own perception.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from arrange.perceived import Pieces
from arrange.runs import ObjectFinal, Verdict
from arrange.scenes.common import placement_errors, slot_holders
from arrange.scenes.task import Task
from arrange.sim.scene import BuiltScene, body_base_pose, object_poses, pose_of
from arrange.sim.world import World


def verify(world: World, built: BuiltScene, pieces: Pieces, task: Task,
           extras: Sequence[tuple[str, int]] = ()) -> Verdict:
    """Both verdicts on the final state: perception's (from `pieces`) and ground truth's (true poses; `extras`
    are (type, body) of objects the spec does not list, such as intruders)."""
    extra = [(t, pose_of(*body_base_pose(world, b), built.spec.kinds[t])) for t, b in extras]
    return Verdict(task.target(), task.read(pieces), task.read_truth(object_poses(world, built), extra))


def objects_final(world: World, built: BuiltScene, extras: Sequence[tuple[str, int]] = ()) -> tuple[ObjectFinal, ...]:
    """Every object's true final pose and type (the spec's, then `extras`), with the slot it stands in."""
    poses = [*object_poses(world, built), *(pose_of(*body_base_pose(world, b), built.spec.kinds[t]) for t, b in extras)]
    types = [ob.type for ob in built.spec.objects] + [t for t, _ in extras]
    where = {k: name for name, k in slot_holders(poses, built.spec.slots).items() if k is not None}
    return tuple(ObjectFinal(t, (float(p.pos[0]), float(p.pos[1]), float(p.pos[2])), float(p.yaw),
                             bool(p.upright), where.get(k))
                 for k, (t, p) in enumerate(zip(types, poses, strict=True)))


def slot_errors(world: World, built: BuiltScene) -> dict[str, float]:
    """For each occupied slot the xy distance (m) from its centre to its object's base centre."""
    return {k: float(v) for k, v in placement_errors(object_poses(world, built), built.spec.slots).items()}


def round_m(x: float, digits: int = 6) -> float | None:
    return round(float(x), digits) if math.isfinite(x) else None
