"""Putting a run's planned faults into the simulated world at their moments, and keeping the record of each.

The injector acts only through the world (moving, removing, adding bodies; commanding the fingers; spoiling a
camera frame), never through the pipeline's knowledge: the loop must notice every fault by what it sees.
Its record (`InjectedFault`) is ground truth, for the report and the benchmark.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from arrange.camera import Frame
from arrange.faults import Fault
from arrange.scenes.spec import ObjectKind
from arrange.sim.arm import Arm
from arrange.sim.bullet import pb
from arrange.sim.scene import BuiltScene, body_base_pose, load_object, reset_object
from arrange.sim.world import World

KNOCK_RANGE = (0.02, 0.06)  # m, how far a knock pushes an object
KNOCK_TRIES = 40  # directions tried before a knock gives up (every one lands on another object)
OVERLAP_TOL = 2e-4  # m: a knocked object reaching this far into another body would not stand there
SLIP_AFTER_STEPS = 40  # physics steps into the carry before the fingers open
SLIP_OPEN_STEPS = 60  # how long they stay open (the object falls) before they close on nothing
LIMBO = (0.0, 4.0, -1.0)  # where a stolen object goes: off the table, out of every camera's view
ASIDE = (LIMBO[0] + 1.0, LIMBO[1], 5.0)  # where a knocked object waits while its new spot is looked for


@dataclass(frozen=True)
class InjectedFault:
    """What the injector did: the fault, when (moves done, simulated time), to which object (its index in the
    scene, -1 for none; extras count on after the spec's objects), from where to where, or why it could not
    (`applied` False: the world was left as it was)."""

    fault: Fault
    moves_done: int
    sim_time: float
    object: int
    type: str
    before: tuple[float, float, float] | None
    after: tuple[float, float, float] | None
    note: str = ""
    applied: bool = True


class Injector:
    """Holds the run's planned faults and applies each at its moment; `extras` are the intruders it added."""

    def __init__(self, faults: tuple[Fault, ...], world: World, built: BuiltScene, rng: np.random.Generator,
                 intruder_kinds: tuple[ObjectKind, ...], targets: tuple[tuple[float, float, float], ...],
                 needed: tuple[int, ...]) -> None:
        """`intruder_kinds`: kinds an intruder may be; `targets`: where one may be put down (target squares,
        compartments); `needed`: indices of the objects the target needs (what a theft takes)."""
        self.faults = faults
        self.world, self.built, self.rng = world, built, rng
        self.intruder_kinds, self.targets, self.needed = intruder_kinds, targets, needed
        self.done: list[InjectedFault] = []
        self.extras: list[tuple[str, int]] = []  # (type, body) of the intruders
        self._stolen: set[int] = set()
        self._frames_seen = 0

    # --- the bodies ------------------------------------------------------------------------------------
    def bodies(self) -> list[tuple[int, str, int]]:
        """(object index, type, body) of every object in the scene, spec objects first, then intruders."""
        out = [(k, ob.type, b) for k, (ob, b) in enumerate(zip(self.built.spec.objects, self.built.object_ids,
                                                               strict=True))]
        base = len(out)
        out += [(base + j, t, b) for j, (t, b) in enumerate(self.extras)]
        return [x for x in out if x[0] not in self._stolen]

    def _record(self, fault: Fault, moves: int, obj: int, t: str, before: tuple[float, float, float] | None,
                after: tuple[float, float, float] | None, note: str = "", applied: bool = True) -> None:
        self.done.append(InjectedFault(fault, moves, self.world.sim_time, obj, t, before, after, note, applied))

    # --- between moves -----------------------------------------------------------------------------------
    def before_move(self, moves_done: int) -> None:
        """Apply the faults due before move number `moves_done` (knock, steal, intrude)."""
        for f in self.faults:
            if f.move == moves_done and f.kind in ("knock", "steal", "intrude") and not self._applied(f):
                getattr(self, f"_{f.kind}")(f, moves_done)

    def _applied(self, f: Fault) -> bool:
        return any(d.fault == f for d in self.done)

    def _knock(self, f: Fault, moves: int) -> None:
        objs = self.bodies()
        k, t, body = objs[int(self.rng.integers(len(objs)))]
        pos, orn = body_base_pose(self.world, body)
        yaw = math.atan2(2 * (orn[3] * orn[2] + orn[0] * orn[1]), 1 - 2 * (orn[1] ** 2 + orn[2] ** 2))
        radius = {b: self._radius(tt) for _, tt, b in objs}
        others = [(body_base_pose(self.world, b)[0], radius[b]) for _, _, b in objs if b != body]
        c = self.world.client
        held = pb.getBasePositionAndOrientation(body, physicsClientId=c), pb.getBaseVelocity(body, physicsClientId=c)
        reset_object(self.world, body, ASIDE)  # out of the way of the rays
        for _ in range(KNOCK_TRIES):
            d = float(self.rng.uniform(*KNOCK_RANGE))
            a = float(self.rng.uniform(-math.pi, math.pi))
            x, y = pos[0] + d * math.cos(a), pos[1] + d * math.sin(a)
            if any(math.hypot(x - o[0], y - o[1]) < radius[body] + r for o, r in others):
                continue
            z = self._flat_support(x, y, radius[body])
            if z is None:
                continue  # off the table, on an edge or a wall: it would not stand
            reset_object(self.world, body, (x, y, z + 0.0005), yaw)
            if self._overlaps(body):  # the rays passed either side of a thin wall: it would stand inside it
                reset_object(self.world, body, ASIDE)
                continue
            self._record(f, moves, k, t, pos, (x, y, z), f"pushed {100 * d:.1f} cm")
            return
        (com, orn_now), (lin, ang) = held  # exactly as it was, tilt and motion too
        pb.resetBasePositionAndOrientation(body, com, orn_now, physicsClientId=c)
        pb.resetBaseVelocity(body, lin, ang, physicsClientId=c)
        self._record(f, moves, k, t, pos, pos, "no free spot to push it to: left where it was", applied=False)

    def _overlaps(self, body: int) -> bool:
        """The body, where it stands now, reaches into another body (a tray wall, an object, the arm)."""
        c = self.world.client
        for k in range(pb.getNumBodies(physicsClientId=c)):
            other = pb.getBodyUniqueId(k, physicsClientId=c)
            if other == body:
                continue
            if any(pt[8] < -OVERLAP_TOL for pt in pb.getClosestPoints(body, other, 0.0, physicsClientId=c)):
                return True
        return False

    def _flat_support(self, x: float, y: float, r: float) -> float | None:
        """The height of the flat surface under a footprint of radius r at (x, y), from rays at its centre and
        rim; None when they do not all meet one flat surface (a wall, an edge, off the table)."""
        pts = [(x, y)] + [(x + r * math.cos(a), y + r * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 8,
                                                                                      endpoint=False)]
        hits = pb.rayTestBatch([(px, py, 0.5) for px, py in pts], [(px, py, -0.05) for px, py in pts],
                               physicsClientId=self.world.client)
        zs = [float(h[3][2]) for h in hits if h[0] >= 0]
        if len(zs) < len(pts) or max(zs) - min(zs) > 0.002:
            return None
        return max(zs)

    def _steal(self, f: Fault, moves: int) -> None:
        left = [k for k in self.needed if k not in self._stolen]
        if not left:
            self._record(f, moves, -1, "", None, None, "nothing left to take", applied=False)
            return
        k = left[int(self.rng.integers(len(left)))]
        body = self.built.object_ids[k]
        pos, _ = body_base_pose(self.world, body)
        reset_object(self.world, body, LIMBO)
        pb.changeDynamics(body, -1, mass=0.0, physicsClientId=self.world.client)  # stays in limbo, still
        pb.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=self.world.client)
        self._stolen.add(k)
        self._record(f, moves, k, self.built.spec.objects[k].type, pos, None, "taken out of the scene")

    def _intrude(self, f: Fault, moves: int) -> None:
        objs = self.bodies()
        taken = [body_base_pose(self.world, b)[0] for _, _, b in objs]
        free = [p for p in self.targets if all(math.hypot(p[0] - q[0], p[1] - q[1]) > 0.03 for q in taken)]
        if not free or not self.intruder_kinds:
            self._record(f, moves, -1, "", None, None, "no free target spot to put an intruder on", applied=False)
            return
        spot = free[int(self.rng.integers(len(free)))]
        kind = self.intruder_kinds[int(self.rng.integers(len(self.intruder_kinds)))]
        body = load_object(self.world, kind, spot, float(self.rng.uniform(-math.pi, math.pi)))
        self.extras.append((kind.type, body))
        self._record(f, moves, len(self.built.spec.objects) + len(self.extras) - 1, kind.type, None, spot,
                     "put down in the scene")

    def _radius(self, t: str) -> float:
        kinds = self.built.spec.kinds
        kd = kinds.get(t) or next((k for k in self.intruder_kinds if k.type == t), None)
        return 0.5 * (kd.max_width or kd.width) if kd is not None else 0.02

    # --- during a carry ------------------------------------------------------------------------------------
    def carrying(self, moves_done: int, arm: Arm) -> None:
        """A slip due in this move: some steps into the carry the fingers open, stay open while the object
        falls, and close again on nothing (as a gripper whose grip gave way)."""
        due = [f for f in self.faults if f.kind == "slip" and f.move == moves_done and not self._applied(f)]
        if not due:
            return
        f = due[0]
        state = {"steps": 0}

        def hook(world: World) -> bool:
            state["steps"] += 1
            if state["steps"] == SLIP_AFTER_STEPS:
                arm.open_now()
                self._record(f, moves_done, -1, "", tuple(float(c) for c in arm.tool_pos()), None,  # type: ignore[arg-type]
                             "the fingers opened during the carry")
            elif state["steps"] == SLIP_AFTER_STEPS + SLIP_OPEN_STEPS:
                arm.set_fingers(0.0)
                return False
            return True

        self.world.add_step_hook(hook)

    # --- camera frames ---------------------------------------------------------------------------------------
    def frame(self, frame: Frame, moves_done: int) -> Frame:
        """A blind fault due: the first frame taken after its move comes back black or garbled."""
        due = [f for f in self.faults if f.kind == "blind" and f.move <= moves_done and not self._applied(f)]
        if not due:
            return frame
        f = due[0]
        if self.rng.random() < 0.5:
            out = replace(frame, rgb=np.zeros_like(frame.rgb))
            note = "black frame"
        else:
            out = replace(frame, rgb=self.rng.integers(0, 256, frame.rgb.shape, dtype=np.uint8),
                          depth=self.rng.uniform(frame.spec.near, frame.spec.far, frame.depth.shape).astype(np.float32))
            note = "garbled frame"
        self._record(f, moves_done, -1, "", None, None, note)
        return out
