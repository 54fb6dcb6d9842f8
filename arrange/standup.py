"""Standing up an object that lies on its side: where to grip it, and where on the table to set it down upright.

The arm grips the lying object across its body (top down, as any pick), lifts it, turns the hand so that the
fingers point sideways with the object's foot down, lowers it onto a clear spot of the table and lets go; the
object is then read, typed and planned as any other. This module is the plan of that move, pure geometry over
what perception saw (never the simulator's poses); the arm's motions are `execute.run_stand_up`.

A chess piece standing on its head is turned over in two such moves: gripped top down on its stem, carried above
a clear spot and turned the same way, it ends lying on its side (`plan_lay_down`); lying, its foot is its higher
end, and a stand-up sets it on its base.

Set down with the hand sideways, the hand (21 cm across its closing direction) and the wrist reach low beside
the object, so the spot needs a clear corridor on the table behind it: no object seen, no raised fixture (board,
tray). The hand points along the tangent of the arm's reach circle (a quarter turn of the wrist either way
keeps the arm's joints near the posture it grips in); which way depends on how the grip fell, so spots are
offered for both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from arrange.perceived import Pieces, UnknownObject
from arrange.scenes.spec import SceneSpec, Slot

GRIP_FROM_END = 0.012  # m, the grip stays this far inside the object's top end
MIN_GRIP_S = 0.033  # m from the foot: set down sideways, the hand's lowest edge is 3.2 cm below the tool point
GRIP_Z = 0.013  # m above the support: the fingertips reach 1.1 cm below the tool point
GRIP_Z_FRACTION = 0.4  # of the lying object's height: its axis, when its profile was not measured
GRIP_RAISE = 0.009  # m, the grip may rise this far above the body's axis (the fingertips stay below it)
OPEN_MARGIN = 0.016  # m, the fingers open this much wider than the object's width
RELEASE_GAP = 0.004  # m, the foot above the table when the fingers let go
RELEASE_MIN_Z = 0.036  # m, the tool point never lower (the hand's edge above the table)
CORRIDOR_BACK = 0.31  # m behind the spot along the hand: hand, wrist and forearm (4 cm above the table 27 cm back)
CORRIDOR_FRONT = 0.04  # m ahead of it (fingertips, the object's foot)
CORRIDOR_HALF = 0.115  # m either side (the hand's half length along its closing direction)
OBJECT_RADIUS = 0.02  # m, what an object seen takes around its centre
FINGER_HALF_WIDTH = 0.0105  # m, a finger across its closing direction
FINGER_THICKNESS = 0.021  # m, a finger outward from its pad
HAND_ABOVE_TOOL = 0.039  # m, the hand's lowest point above the tool point
HAND_HALF_WIDTH = 0.021  # m, the hand's lowest part across its closing direction
HAND_HALF_LENGTH = 0.104  # m, and along it
SPOT_RADII = (0.34, 0.62)  # m from the arm's base: where the sideways hand reaches down to the table
SPOT_STEP = 0.02  # m between candidate spots
SPOTS_OFFERED = 16  # per side
TRAVEL_MARGIN = 0.12  # m above the scene's tallest kind: the height the hand carries at
HEAD_GRIP_DEPTH = 0.02  # m below the top of a piece on its head: on its stem, under the base (at most 9 mm)
LAY_DOWN_YAWS = 8  # closing directions tried for the grip on a piece standing on its head


@dataclass(frozen=True)
class Spot:
    """Where to set the object down: xy on the table, and `side` +1 / -1: the hand points along the tangent of
    the reach circle toward larger (+1) or smaller (-1) bearings, its closing direction's normal up (+1) or
    down (-1)."""

    xy: tuple[float, float]
    side: int


@dataclass(frozen=True)
class StandUp:
    """One stand-up move: grip the lying object at `grip` (tool point, world) closing along `yaw`, its body
    along `axis` (from the foot), gripped `grip_s` from its foot; then set it down upright at the first of
    `spots` the arm can reach, the tool point `release_z` above `surface_z`."""

    grip: tuple[float, float, float]
    yaw: float
    open_width: float
    axis: tuple[float, float]
    grip_s: float
    spots: tuple[Spot, ...]
    surface_z: float
    release_z: float
    travel_z: float
    seen_at: tuple[float, float]
    either_way: bool = False  # gripped along the hand's axis (a piece on its head, laid down): the hand may turn
    # to either side


class NoRoom(ValueError):
    """No way to stand the object up: something stands too near it to grip (`blocker`: where it stands), or no
    clear spot for the hand."""

    def __init__(self, message: str, blocker: tuple[float, float] | None = None) -> None:
        super().__init__(message)
        self.blocker = blocker


def plan_stand_up(obj: UnknownObject, pieces: Pieces, spec: SceneSpec, surface_z: float = 0.0) -> StandUp:
    """The stand-up move for one lying object (`obj.lying` set), around everything else `pieces` shows and the
    scene's raised slots; NoRoom when there is none."""
    ly = obj.lying
    if ly is None:
        raise NoRoom(f"the object at ({obj.xy[0]:.3f}, {obj.xy[1]:.3f}) does not look like one lying on its side")
    s = min(ly.length - GRIP_FROM_END, max(MIN_GRIP_S, 0.5 * ly.length))
    gx, gy = ly.point(s)
    open_width = min(0.08, ly.width + OPEN_MARGIN)
    rest = [(p.xy, p.z + p.height) for p in pieces.pieces] + [(u.xy, u.z + u.height) for u in pieces.unknown
                                                                 if u is not obj]
    others = np.array([xy for xy, _ in rest]).reshape(-1, 2)
    # the pads close on the body's widest line (its axis, half its height there) or up to GRIP_RAISE above it,
    # when that takes the hand over a neighbour
    axis_z = 0.5 * ly.top_at(s) if ly.tops else GRIP_Z_FRACTION * obj.height
    heights = [obj.z + max(GRIP_Z, axis_z + d) for d in (0.0, 0.5 * GRIP_RAISE, GRIP_RAISE)]
    why, blocker = "", None
    for gz in heights:
        why, blocker = _grip_blocked(rest, (gx, gy), gz, ly.axis, open_width)
        if not why:
            break
    if why:
        raise NoRoom(why, blocker)
    yaw = math.atan2(ly.axis[1], ly.axis[0]) + 0.5 * math.pi
    raised = [s_ for s_ in spec.slots if s_.pos[2] > surface_z + 0.001]
    spots = clear_spots(ly.point(0.5 * ly.length), others, raised_boxes(raised))
    if not spots:
        raise NoRoom("no clear spot on the table to set the object down with the hand sideways")
    travel = max(k.height for k in spec.kinds.values()) + TRAVEL_MARGIN
    return StandUp((gx, gy, gz), yaw, open_width, ly.axis, s, spots, surface_z,
                   surface_z + max(s + RELEASE_GAP, RELEASE_MIN_Z), travel, obj.xy)


def plan_lay_down(obj: UnknownObject, pieces: Pieces, spec: SceneSpec, surface_z: float = 0.0) -> StandUp:
    """The move that lays a piece standing on its head (`obj.upside_down`, its kind `obj.best_guess`) on its side:
    gripped top down on its stem, turned with the hand as a stand-up turns, set down on a clear spot; lying, its
    foot is its higher end and a stand-up stands it on its base. NoRoom when there is no way."""
    kind = spec.kinds.get(obj.best_guess)
    if not obj.upside_down or kind is None:
        raise NoRoom(f"the object at ({obj.xy[0]:.3f}, {obj.xy[1]:.3f}) does not look like a piece on its head")
    gz = obj.z + max(GRIP_Z, kind.height - HEAD_GRIP_DEPTH)
    open_width = min(0.08, kind.max_width + OPEN_MARGIN)
    rest = [(p.xy, p.z + p.height) for p in pieces.pieces] + [(u.xy, u.z + u.height) for u in pieces.unknown
                                                                 if u is not obj]
    why, blocker = "", None
    for k in range(LAY_DOWN_YAWS):
        yaw = math.pi * k / LAY_DOWN_YAWS
        why, blocker = _grip_blocked(rest, obj.xy, gz, (-math.sin(yaw), math.cos(yaw)), open_width)
        if not why:
            break
    if why:
        raise NoRoom(why, blocker)
    others = np.array([xy for xy, _ in rest]).reshape(-1, 2)
    raised = [s_ for s_ in spec.slots if s_.pos[2] > surface_z + 0.001]
    spots = clear_spots(obj.xy, others, raised_boxes(raised))
    if not spots:
        raise NoRoom("no clear spot on the table to lay the object down with the hand sideways")
    travel = max(k.height for k in spec.kinds.values()) + TRAVEL_MARGIN
    lying_low = 0.5 * kind.base_width + RELEASE_GAP  # its foot's rim above the table when let go
    return StandUp((obj.xy[0], obj.xy[1], gz), yaw, open_width, (math.cos(yaw), math.sin(yaw)), 0.0, spots,
                   surface_z, surface_z + max(lying_low, RELEASE_MIN_Z), travel, obj.xy, either_way=True)


def _grip_blocked(rest: Sequence[tuple[tuple[float, float], float]], g: tuple[float, float], gz: float,
                  axis: tuple[float, float], open_width: float) -> tuple[str, tuple[float, float] | None]:
    """What stands in the way of gripping at (g, gz) across a body along `axis` ("" when nothing), and where it
    stands: the fingers close across the body, the hand above them spans 21 cm that way and stands 3.9 cm higher.
    `rest` holds (xy, top z) of everything else seen."""
    for (x, y), top in rest:
        a = abs((x - g[0]) * axis[0] + (y - g[1]) * axis[1])
        c = abs((x - g[0]) * axis[1] - (y - g[1]) * axis[0])
        finger = a < FINGER_HALF_WIDTH + OBJECT_RADIUS and c < open_width / 2 + FINGER_THICKNESS + OBJECT_RADIUS
        hand = (top > gz + HAND_ABOVE_TOOL and a < HAND_HALF_WIDTH + OBJECT_RADIUS
                and c < HAND_HALF_LENGTH + OBJECT_RADIUS)
        if finger or hand:
            return (f"the object at ({x:.3f}, {y:.3f}) stands in the way of the "
                    f"{'fingers' if finger else 'hand'} gripping the lying object"), (x, y)
    return "", None


def raised_boxes(slots: Sequence[Slot]) -> np.ndarray:
    """(x0, x1, y0, y1) of each of `slots` (board squares, compartments: raised above the table) with a margin for
    their edges and walls."""
    m = 0.005
    return np.array([(s.pos[0] - s.size[0] / 2 - m, s.pos[0] + s.size[0] / 2 + m,
                      s.pos[1] - s.size[1] / 2 - m, s.pos[1] + s.size[1] / 2 + m) for s in slots]).reshape(-1, 4)


def clear_spots(near: tuple[float, float], objects: np.ndarray, boxes: np.ndarray) -> tuple[Spot, ...]:
    """Spots on the table (nearest `near` first) whose corridor for the sideways hand holds no object and no raised
    slot: up to SPOTS_OFFERED for each side the hand may point to."""
    radii = np.arange(SPOT_RADII[0], SPOT_RADII[1] + 1e-9, SPOT_STEP)
    cands = []
    for r in radii:
        n = int(math.ceil(math.pi * r / SPOT_STEP))
        for b in np.linspace(-0.5 * math.pi, 0.5 * math.pi, n):
            cands.append((r * math.cos(b), r * math.sin(b), b))
    cands.sort(key=lambda c: (math.hypot(c[0] - near[0], c[1] - near[1]), c[2]))
    out: dict[int, list[Spot]] = {1: [], -1: []}
    for x, y, b in cands:
        for side in (1, -1):
            if len(out[side]) < SPOTS_OFFERED and _corridor_clear(x, y, b, side, objects, boxes):
                out[side].append(Spot((float(x), float(y)), side))
        if all(len(v) >= SPOTS_OFFERED for v in out.values()):
            break
    return (*out[1], *out[-1])


def _corridor_clear(x: float, y: float, b: float, side: int, objects: np.ndarray, boxes: np.ndarray) -> bool:
    d = np.array([-math.sin(b), math.cos(b)]) * side  # where the fingers point
    c = np.array([d[1], -d[0]])
    p = np.array([x, y])
    if objects.size:
        rel = objects - p
        along, across = rel @ d, rel @ c
        m = OBJECT_RADIUS
        if np.any((along > -CORRIDOR_BACK - m) & (along < CORRIDOR_FRONT + m) & (np.abs(across) < CORRIDOR_HALF + m)):
            return False
    if boxes.size:
        # the corridor's corners and centre line against each box (boxes are small next to the corridor)
        corners = np.array([p + a * d + w * c for a in np.linspace(-CORRIDOR_BACK, CORRIDOR_FRONT, 8)
                            for w in np.linspace(-CORRIDOR_HALF, CORRIDOR_HALF, 7)])
        inside = ((corners[:, None, 0] >= boxes[None, :, 0]) & (corners[:, None, 0] <= boxes[None, :, 1])
                  & (corners[:, None, 1] >= boxes[None, :, 2]) & (corners[:, None, 1] <= boxes[None, :, 3]))
        if inside.any():
            return False
        # a box wholly inside the corridor
        ctr = np.column_stack([(boxes[:, 0] + boxes[:, 1]) / 2, (boxes[:, 2] + boxes[:, 3]) / 2]) - p
        along, across = ctr @ d, ctr @ c
        if np.any((along > -CORRIDOR_BACK) & (along < CORRIDOR_FRONT) & (np.abs(across) < CORRIDOR_HALF)):
            return False
    return True
