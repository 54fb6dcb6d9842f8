"""A tour turned into pick-and-place steps: where to grip, how wide, at which yaw, where to put down.

Pure data and geometry (no simulator): pick points are the problem's item positions (from
perception in a demo), place points the slot centres of the scene spec, grasp height and width
come from the object kinds. The closing direction of the fingers (yaw) is chosen per step to
keep the fingers and the hand clear of the objects standing nearby at that moment and of the
scene's fixed keep-out boxes (`spec.extras["keep_out"]`, e.g. the conveyor's belt beside the tray).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from arrange.problem import Problem
from arrange.scenes.rig import PARK_POS, VIA_POS
from arrange.scenes.spec import ObjectKind, SceneSpec
from arrange.solver.check import check
from arrange.solver.types import Move


class PlanError(ValueError):
    """A tour cannot be planned (index out of range, type mismatch, unknown kind); names the field."""


# Gripper geometry in the tool frame (u: closing direction, v: across it, z: up from the tool point),
# measured from the Panda's collision meshes: boxes (u from the pad face outward or |u| limit, |v|, z0, z1).
FINGER_BOTTOM = -0.007  # m, fingertips below the tool point
FINGER_BOXES = (  # (outward thickness beyond the pad face, half width along v, z0, z1)
    (0.020, 0.0105, FINGER_BOTTOM, 0.012),
    (0.0265, 0.0105, 0.012, 0.047),
)
HAND_BOTTOM = 0.039  # m, the hand's lowest point above the tool point
HAND_BOXES = (  # (half length along u, half width along v, z0, z1): the hand narrows toward the fingers
    (0.101, 0.021, HAND_BOTTOM, 0.055),
    (0.103, 0.028, 0.055, 0.085),
    (0.104, 0.032, 0.085, 0.30),
)
HAND_HALF_LENGTH = 0.104
MAX_OPEN = 0.08  # m, widest finger gap
CLEARANCE_CAP = 0.05  # clearances beyond this count as "free"

Profile = tuple[tuple[float, float, float], ...]  # (z0, z1, radius) bands of an object, from its base
Box = tuple[float, float, float, float, float, float]  # a fixed keep-out box: xmin, xmax, ymin, ymax, zmin, zmax


@dataclass(frozen=True)
class PlanParams:
    """Tunables of planning: finger opening margin, travel height margin and yaw search."""

    open_margin: float = 0.008  # m, each side, beyond the object's widest extent
    min_open_margin: float = 0.003  # m, each side: the least opening when neighbours leave no room for more
    release_margin: float = 0.006  # m, each side, beyond the grasp width when letting go
    travel_margin: float = 0.025  # m, carried objects pass this far above the tallest object
    yaw_candidates: int = 24  # symmetric objects: yaws tried in [0, pi)
    good_clearance: float = 0.012  # m, clearances at least this large count as equally good
    # m, gaps to fixed keep-out boxes at least this large count as clear; they are weighed first (a finger on a
    # fixture holds the object above its slot, a neighbour only yields)
    fixture_margin: float = 0.004
    single_band: bool = False  # keep the pads on one width band of stepped profiles (experimental)
    hand_margin: float = 0.006  # m, the hand stays this far above the top of the object it grips
    tip_depth: float = 0.015  # m, the fingertips reach at least this far below the object's top
    rest_z: float = 0.25  # m, tool height at the start and end point

    def __post_init__(self) -> None:
        for name in ("open_margin", "min_open_margin", "release_margin", "travel_margin", "rest_z", "hand_margin",
                     "tip_depth", "good_clearance", "fixture_margin"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"{name}: expected a non-negative length in m, got {v!r}")
        if not (isinstance(self.yaw_candidates, int) and 1 <= self.yaw_candidates <= 360):
            raise ValueError(f"yaw_candidates: expected an integer in 1..360, got {self.yaw_candidates!r}")


@dataclass(frozen=True)
class PickPlace:
    """One step: pick item `item` at `pick` (base centre) and put it on `place` (slot surface centre).

    `grasp_z` is the tool height above the object's base when closing, `grasp_width` the expected
    gap between the fingers when holding it, `open_width` the gap when approaching, `release_width`
    the gap when letting go (small, to spare the neighbours). Yaws are the
    world angles of the closing direction at pick and at place; the clearances (m) say how close the
    gripper comes to a neighbour there (CLEARANCE_CAP when nothing is near).
    """

    index: int
    item: int
    placeholder: int
    type: str
    section: int
    pick: tuple[float, float, float]
    place: tuple[float, float, float]
    grasp_z: float
    grasp_width: float
    open_width: float
    release_width: float
    height: float
    pick_yaw: float
    place_yaw: float
    pick_clearance: float
    place_clearance: float
    slot: str = ""
    travel_z: float = 0.0  # tool height for moving to this pick and carrying this object over the scene
    flat_faces: bool = False  # the fingers meet flat faces (not a solid of revolution)


Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Transit:
    """The empty hand moving through waypoints, each along an arc about the base (to the park pose and back).

    `yaws[k]` is the closing angle at waypoint k (None: keep the current one); `settle_steps` let the scene
    come to rest afterwards.
    """

    name: str
    waypoints: tuple[Vec3, ...]
    yaws: tuple[float | None, ...]
    speed: float = 0.9
    settle_steps: int = 0

    def __post_init__(self) -> None:
        if len(self.yaws) != len(self.waypoints):
            raise PlanError(f"Transit({self.name}).yaws: expected {len(self.waypoints)} yaws, got {len(self.yaws)}")


Step = PickPlace | Transit


@dataclass(frozen=True)
class Plan:
    """Steps in order (pick-and-place steps in tour order, transits between), with the highest travel height
    and the rest points."""

    steps: tuple[Step, ...]
    travel_z: float
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    name: str = ""

    def __len__(self) -> int:
        return len(self.steps)

    @property
    def moves(self) -> tuple[PickPlace, ...]:
        """The pick-and-place steps alone."""
        return tuple(st for st in self.steps if isinstance(st, PickPlace))

    def then(self, *steps: Step) -> Plan:
        """This plan with steps appended (e.g. a transit to the park pose)."""
        return Plan((*self.steps, *steps), self.travel_z, self.start, self.end, self.name)

    def after(self, *steps: Step) -> Plan:
        """This plan with steps put first (e.g. a transit back from the park pose)."""
        return Plan((*steps, *self.steps), self.travel_z, self.start, self.end, self.name)


def park_transit(settle_steps: int) -> Transit:
    """To the park pose behind the base (out of the overhead camera's view), by way of the point in front."""
    return Transit("park", (VIA_POS, PARK_POS), (0.0, 0.0), settle_steps=settle_steps)


def unpark_transit(to: Vec3) -> Transit:
    """Back from the park pose to `to` (a tour's start), along the arc the arm took to get there."""
    return Transit("unpark", (VIA_POS, to), (0.0, None))


def make_plan(
    problem: Problem,
    tour: Sequence[Move],
    spec: SceneSpec,
    params: PlanParams | None = None,
    item_yaw: Sequence[float] | None = None,
    pick_z: float | Sequence[float] | None = None,
    placeholder_slots: Sequence[int] | None = None,
) -> Plan:
    """Turn a tour of `problem` into steps using the kinds and slots of the scene `spec`.

    `item_yaw`: the objects' yaws as perceived (only used for kinds that are not symmetric; 0 if
    unknown). `pick_z`: height of the surface the items stand on (one value or one per item;
    default: the item's third coordinate if the problem is 3D, else `spec.extras["pick_z"]`, else
    the common base height of the scene's objects if they all share one (the belt), else 0).
    `placeholder_slots`: the slot index of each placeholder (default: the identity, as
    `spec.problem` builds it). Fixed bodies the fingers must not touch come from
    `spec.extras["keep_out"]` (see `keep_out_boxes`).
    """
    prm = params or PlanParams()
    fixed = keep_out_boxes(spec)
    kinds: Mapping[str, ObjectKind] = spec.kinds
    slots = spec.slots
    n, m = problem.n_items, problem.n_placeholders
    ph_slot = list(range(m)) if placeholder_slots is None else [int(k) for k in placeholder_slots]
    if len(ph_slot) != m:
        raise PlanError(f"placeholder_slots: expected {m} slot indices, got {len(ph_slot)}")
    for k, si in enumerate(ph_slot):
        if not (0 <= si < len(slots)):
            raise PlanError(f"placeholder_slots[{k}]: {si!r} is not a slot index (0..{len(slots) - 1})")
    if item_yaw is not None and len(item_yaw) != n:
        raise PlanError(f"item_yaw: expected {n} yaws (one per item), got {len(item_yaw)}")
    zs = _pick_heights(problem, spec, pick_z)
    for it in problem.items:
        if it.type not in kinds:
            raise PlanError(f"items: type {it.type!r} has no object kind in scene {spec.name!r}")
    if problem.is_rearrangement:  # items may move more than once, spots be used again: simulate occupancy
        verdict = check(problem, tuple(tour))
        if not verdict.feasible:
            raise PlanError("tour: " + "; ".join(verdict.errors))
    seen_i: set[int] = set()
    seen_p: set[int] = set()
    for k, mv in enumerate(tour):
        if problem.is_rearrangement:
            continue
        if not (0 <= mv.item < n):
            raise PlanError(f"tour[{k}].item: {mv.item!r} is not an item index (0..{n - 1})")
        if not (0 <= mv.placeholder < m):
            raise PlanError(f"tour[{k}].placeholder: {mv.placeholder!r} is not a placeholder index (0..{m - 1})")
        if mv.item in seen_i:
            raise PlanError(f"tour[{k}].item: item {mv.item} is moved twice")
        if mv.placeholder in seen_p:
            raise PlanError(f"tour[{k}].placeholder: placeholder {mv.placeholder} is filled twice")
        it, ph = problem.items[mv.item], problem.placeholders[mv.placeholder]
        if it.type != ph.type:
            raise PlanError(f"tour[{k}]: item {mv.item} of type {it.type!r} into placeholder "
                            f"{mv.placeholder} of type {ph.type!r}")
        seen_i.add(mv.item)
        seen_p.add(mv.placeholder)

    tallest = max(kinds[it.type].height for it in problem.items)
    grip_max = max(grasp_height(kinds[it.type], prm) for it in problem.items)
    surf = max([*zs, *(sl.pos[2] for sl in slots)])
    travel_z = surf + grip_max + tallest + prm.travel_margin
    empty_z = surf + tallest + prm.travel_margin - FINGER_BOTTOM  # fingertips clear of every object

    # the scene as the plan sees it: where each object stands now (x, y, z_base, profile), and its yaw
    profiles = {t: kind_profile(kd) for t, kd in kinds.items()}
    standing: dict[int, tuple[float, float, float, Profile]] = {}
    for i, it in enumerate(problem.items):
        standing[i] = (it.pos[0], it.pos[1], zs[i], profiles[it.type])
    yaw_of = [0.0 if item_yaw is None else float(a) for a in (item_yaw or [0.0] * n)]
    steps = []
    yaw_now = 0.0  # the closing angle of the previous grasp: prefer turning the wrist little
    for k, mv in enumerate(tour):
        it = problem.items[mv.item]
        kd = kinds[it.type]
        slot = slots[ph_slot[mv.placeholder]]
        x, y, z, _ = standing[mv.item]
        pick = (float(x), float(y), float(z))
        place = (float(slot.pos[0]), float(slot.pos[1]), float(slot.pos[2]))
        symmetric = kd.symmetric
        if symmetric or item_yaw is None:
            open_w = min(MAX_OPEN, max(kd.width, _max_width(kd)) + 2 * prm.open_margin)
        else:  # the fingers meet the object square to its faces: its grasp width is what passes between them
            open_w = min(MAX_OPEN, kd.width + 2 * prm.open_margin)
        release_w = min(open_w, kd.width + 2 * prm.release_margin)
        del standing[mv.item]
        others = list(standing.values())
        obj_yaw = yaw_of[mv.item]
        if symmetric:
            cands = [math.pi * j / prm.yaw_candidates for j in range(prm.yaw_candidates)]
        else:
            period = float(kd.yaw_period or 0.5 * math.pi)
            cands = [obj_yaw + period * j for j in range(max(1, math.ceil(math.pi / period - 1e-9)))]
        gz = grasp_height(kd, prm)

        def choose(c: Sequence[float], at: tuple[float, float, float], w: float, prefer: float,
                   gz: float = gz, others: list[tuple[float, float, float, Profile]] = others,
                   ) -> tuple[float, float]:
            return _best_yaw(c, at, gz, w, others, prefer, prm.good_clearance, fixed, prm.fixture_margin)

        pick_yaw, pick_cl = choose(cands, pick, open_w, yaw_now)
        # neighbours in the way at every yaw (an object between full compartments): open less wide, down to
        # `min_open_margin` a side beyond the widest part the fingertips pass on the way down (a rook's crown),
        # and take the widest opening that clears them (or the one that comes closest)
        if symmetric:
            passed = 2 * max((r for _, z1, r in profiles[it.type] if z1 > gz + FINGER_BOTTOM), default=0.0)
        else:
            passed = _max_width(kd) if item_yaw is None else kd.width
        narrow = open_w - 0.001
        while pick_cl < 0.0 and narrow >= max(kd.width, passed) + 2 * prm.min_open_margin - 1e-9:
            yaw_n, cl_n = choose(cands, pick, narrow, yaw_now)
            if cl_n > pick_cl + 1e-9:
                open_w, pick_yaw, pick_cl = narrow, yaw_n, cl_n
            narrow -= 0.001
        release_w = min(open_w, release_w)
        # objects that are not round end square to the slot: the wrist turns them by whole periods
        any_yaw = [math.pi * j / prm.yaw_candidates for j in range(prm.yaw_candidates)]
        if symmetric:
            place_yaw, place_cl = choose(any_yaw, place, release_w, pick_yaw)
        else:
            # prefer ending square to the slot (the wrist turns the object by whole periods); where the
            # neighbours leave no room for that, any yaw will do: every object fits its slot at any yaw
            square = [pick_yaw - obj_yaw + c - obj_yaw for c in cands]
            place_yaw, place_cl = choose(square, place, release_w, pick_yaw)
            if place_cl < prm.good_clearance:
                alt_yaw, alt_cl = choose(any_yaw, place, release_w, pick_yaw)
                if alt_cl > place_cl + 1e-9:
                    place_yaw, place_cl = alt_yaw, alt_cl
        yaw_now = place_yaw
        yaw_of[mv.item] = obj_yaw + place_yaw - pick_yaw  # the wrist turned the object with it
        steps.append(PickPlace(
            index=k, item=mv.item, placeholder=mv.placeholder, type=it.type, section=it.section,
            pick=pick, place=place, grasp_z=gz,
            grasp_width=grasp_width(kd, gz) if prm.single_band else float(kd.width),
            open_width=float(open_w), release_width=float(release_w), height=float(kd.height),
            pick_yaw=_wrap_half(pick_yaw),
            place_yaw=_wrap_half(place_yaw), pick_clearance=pick_cl, place_clearance=place_cl,
            slot=slot.name,
            travel_z=float(max(empty_z, surf + gz + tallest + prm.travel_margin)),
            flat_faces=not symmetric,
        ))
        standing[mv.item] = (place[0], place[1], place[2], profiles[it.type])
    start = (float(problem.start[0]), float(problem.start[1]), max(prm.rest_z, travel_z))
    end = (float(problem.end[0]), float(problem.end[1]), max(prm.rest_z, travel_z))
    return Plan(tuple(steps), float(travel_z), start, end, problem.name)


PAD_SPAN = (-0.007, 0.010)  # m, where the finger pads touch, relative to the tool point


def grasp_height(kind: ObjectKind, params: PlanParams) -> float:
    """Tool height above the object's base for gripping.

    The kind's `grasp_z`, raised where needed so that the hand (HAND_BOTTOM above the tool point)
    clears the object's top, and kept low enough for the fingertips to reach `tip_depth` below it.
    With `params.single_band`, where the object's profile steps in width (chess pieces), the pads
    are kept on one band of a single width (measured: it trades tilted bishops for slipping pawns,
    so it is off by default).
    """
    need = kind.height - HAND_BOTTOM + params.hand_margin
    cap = kind.height - params.tip_depth - FINGER_BOTTOM
    z = float(min(max(kind.grasp_z, need), max(cap, kind.grasp_z)))
    bands = _merged_bands(kind_profile(kind))
    if not params.single_band or len(bands) < 2:
        return z
    lo_pad, hi_pad = PAD_SPAN
    best: float | None = None
    for z0, z1, _ in bands:
        a, b = max(z0 + 0.001 - lo_pad, need), min(z1 - 0.001 - hi_pad, cap)
        if a > b:
            continue
        cand = min(max(z, a), b)
        if best is None or abs(cand - z) < abs(best - z):
            best = cand
    return float(z if best is None else best)


def _merged_bands(prof: Profile) -> list[tuple[float, float, float]]:
    """The profile as height bands of one radius each (the widest part there), bottom to top,
    neighbours of (nearly) equal radius merged."""
    cuts = sorted({z for z0, z1, _ in prof for z in (z0, z1)})
    out: list[tuple[float, float, float]] = []
    for z0, z1 in zip(cuts[:-1], cuts[1:], strict=True):
        rs = [r for a, b, r in prof if a <= z0 + 1e-9 and b >= z1 - 1e-9]
        if not rs:
            continue
        r = max(rs)
        if out and abs(out[-1][2] - r) < 5e-4 and abs(out[-1][1] - z0) < 1e-9:
            out[-1] = (out[-1][0], z1, max(r, out[-1][2]))
        else:
            out.append((z0, z1, r))
    return out


def grasp_width(kind: ObjectKind, z: float) -> float:
    """The object's width across the fingers at grip height `z` (the profile's band there, else the kind's)."""
    bands = _merged_bands(kind_profile(kind))
    if len(bands) < 2:
        return float(kind.width)
    for z0, z1, r in bands:
        if z0 <= z <= z1:
            return float(min(2 * r, kind.width) if abs(z - kind.grasp_z) < 1e-9 else 2 * r)
    return float(kind.width)


def _pick_heights(problem: Problem, spec: SceneSpec, pick_z: float | Sequence[float] | None) -> list[float]:
    n = problem.n_items
    if pick_z is None:
        if problem.dim == 3:
            return [float(it.pos[2]) for it in problem.items]
        if "pick_z" in spec.extras:
            return [float(spec.extras["pick_z"])] * n
        # a scene whose objects all stand on one surface (the table, a belt): that surface's height
        heights = {round(float(ob.pos[2]), 6) for ob in spec.objects}
        return [heights.pop() if len(heights) == 1 else 0.0] * n
    if isinstance(pick_z, int | float):
        return [float(pick_z)] * n
    zs = [float(v) for v in pick_z]
    if len(zs) != n:
        raise PlanError(f"pick_z: expected {n} heights (one per item), got {len(zs)}")
    return zs


def _max_width(kind: ObjectKind) -> float:
    return float(kind.max_width or kind.width)


def kind_profile(kind: ObjectKind) -> Profile:
    """The (z0, z1, radius) bands that bound an object kind: from its collision parts when it lists them
    (chess pieces are thinner above their foot), else one cylinder around it all."""
    if kind.parts:
        out = []
        for part in kind.parts:
            if part.shape == "cylinder" or part.shape == "hexagon":
                r = float(part.radius)
            else:
                r = 0.5 * math.hypot(float(part.sx), float(part.sy))
            out.append((float(part.z0), float(part.z1), r))
        return tuple(out)
    r = 0.5 * max(kind.base_width, _max_width(kind), kind.width)
    return ((0.0, kind.height, r),)


def _wrap_half(a: float) -> float:
    """An angle taken modulo pi into [-pi/2, pi/2) (the two fingers are alike)."""
    return (a + 0.5 * math.pi) % math.pi - 0.5 * math.pi


def _best_yaw(
    cands: Sequence[float], at: tuple[float, float, float], grasp_z: float, open_w: float,
    others: Sequence[tuple[float, float, float, Profile]], prefer: float, good: float,
    fixed: Sequence[Box] = (), fixed_margin: float = 0.004,
) -> tuple[float, float]:
    """The candidate yaw with the largest gripper clearance near `at` (clearances above `good` count
    alike); among equals the one needing the least wrist turn from `prefer` (mod pi).

    Fixed boxes come first: only yaws whose gap to them is largest (gaps above `fixed_margin` alike)
    compete on the clearance from objects. The clearance returned is the smaller of the two."""
    reach = HAND_HALF_LENGTH + CLEARANCE_CAP + 0.05
    near = [o for o in others if math.hypot(o[0] - at[0], o[1] - at[1]) < reach]
    near_fixed = [b for b in fixed if _rect_point_distance(b, at[0], at[1]) < reach]
    scored = []
    for yaw in cands:
        cl = gripper_clearance(yaw, at, grasp_z, open_w, near)
        fcl = fixture_clearance(yaw, at, grasp_z, open_w, near_fixed) if near_fixed else CLEARANCE_CAP
        turn = abs(_wrap_half(yaw - prefer))
        scored.append((-min(fcl, fixed_margin), -min(cl, good), turn, yaw, min(cl, fcl)))
    scored.sort(key=lambda t: (round(t[0], 9), round(t[1], 9), t[2]))
    _, _, _, yaw, cl = scored[0]
    return yaw, min(cl, CLEARANCE_CAP)


def _gripper_boxes(tool_z: float, open_w: float) -> list[tuple[float, float, float, float, float]]:
    """The fingers open to `open_w` and the tapered hand as boxes (u0, u1, v half-width, z0, z1) in the tool
    frame, at world heights for the tool at `tool_z`."""
    half = open_w / 2
    boxes = []
    for t, vh, z0, z1 in FINGER_BOXES:
        boxes.append((half, half + t, vh, tool_z + z0, tool_z + z1))
        boxes.append((-half - t, -half, vh, tool_z + z0, tool_z + z1))
    for hl, vh, z0, z1 in HAND_BOXES:
        boxes.append((-hl, hl, vh, tool_z + z0, tool_z + z1))
    return boxes


def gripper_clearance(
    yaw: float, at: tuple[float, float, float], grasp_z: float, open_w: float,
    others: Sequence[tuple[float, float, float, Profile]],
) -> float:
    """Smallest horizontal gap (m) between the gripper at its grasp pose and the objects `others`.

    The gripper is a few boxes (two fingers open to `open_w`, the tapered hand) in the tool frame;
    each object (x, y, z_base, profile) is a stack of upright cylinders. Pairs that do not overlap in
    height do not count. Negative means overlap; CLEARANCE_CAP when nothing is near.
    """
    cu, su = math.cos(yaw), math.sin(yaw)
    boxes = _gripper_boxes(at[2] + grasp_z, open_w)
    best = CLEARANCE_CAP
    for ox, oy, oz, prof in others:
        dx, dy = ox - at[0], oy - at[1]
        u = dx * cu + dy * su
        v = -dx * su + dy * cu
        for pz0, pz1, r in prof:
            for u0, u1, vh, bz0, bz1 in boxes:
                if oz + pz1 <= bz0 or oz + pz0 >= bz1:
                    continue
                du = max(u0 - u, 0.0, u - u1)
                dv = max(abs(v) - vh, 0.0)
                inside = du == 0.0 and dv == 0.0  # the object's axis is inside the box: depth counts
                d = -r - min(u - u0, u1 - u, vh - abs(v)) if inside else math.hypot(du, dv) - r
                best = min(best, d)
    return float(best)


def keep_out_boxes(spec: SceneSpec) -> tuple[Box, ...]:
    """The fixed boxes the gripper must stay clear of, from `spec.extras["keep_out"]` (none if absent).

    Each is (xmin, xmax, ymin, ymax, zmin, zmax) in m, world frame; checked here so a bad scene fails early.
    """
    raw = spec.extras.get("keep_out", ())
    out = []
    for k, b in enumerate(raw):
        vals = tuple(float(v) for v in b)
        if len(vals) != 6 or not all(math.isfinite(v) for v in vals):
            raise PlanError(f"extras.keep_out[{k}]: expected 6 finite numbers (xmin, xmax, ymin, ymax, zmin, zmax), "
                            f"got {b!r}")
        if vals[0] > vals[1] or vals[2] > vals[3] or vals[4] > vals[5]:
            raise PlanError(f"extras.keep_out[{k}]: expected min <= max on each axis, got {b!r}")
        out.append(vals)
    return tuple(out)  # type: ignore[arg-type]


def fixture_clearance(yaw: float, at: tuple[float, float, float], grasp_z: float, open_w: float,
                      boxes: Sequence[Box]) -> float:
    """Smallest horizontal gap (m) between the gripper at its grasp pose and fixed axis-aligned boxes.

    The same finger and hand boxes as `gripper_clearance`; pairs that do not overlap in height do not
    count. Negative means overlap (the depth of the shallowest way out); CLEARANCE_CAP when nothing is near.
    """
    cu, su = math.cos(yaw), math.sin(yaw)
    parts = _gripper_boxes(at[2] + grasp_z, open_w)
    best = CLEARANCE_CAP
    for bx0, bx1, by0, by1, bz0, bz1 in boxes:
        rect = [(bx0, by0), (bx1, by0), (bx1, by1), (bx0, by1)]
        for u0, u1, vh, z0, z1 in parts:
            if bz1 <= z0 or bz0 >= z1:
                continue
            poly = [(at[0] + u * cu - v * su, at[1] + u * su + v * cu) for u, v in ((u0, -vh), (u1, -vh), (u1, vh),
                                                                                      (u0, vh))]
            best = min(best, _polygon_gap(poly, rect))
    return float(best)


def _polygon_gap(a: Sequence[tuple[float, float]], b: Sequence[tuple[float, float]]) -> float:
    """Distance between two convex polygons (vertices in order); minus the smallest overlap depth if they meet."""
    depth = math.inf
    for poly in (a, b):
        for k in range(len(poly)):
            (x0, y0), (x1, y1) = poly[k], poly[(k + 1) % len(poly)]
            nx, ny = y1 - y0, x0 - x1
            ln = math.hypot(nx, ny)
            if ln == 0.0:
                continue
            nx, ny = nx / ln, ny / ln
            pa = [x * nx + y * ny for x, y in a]
            pb = [x * nx + y * ny for x, y in b]
            overlap = min(max(pa), max(pb)) - max(min(pa), min(pb))
            if overlap <= 0.0:  # separated: the exact distance is the nearest vertex-to-edge pair
                return min(min(_segment_distance(p, q[k], q[(k + 1) % len(q)]) for k in range(len(q)) for p in r)
                           for r, q in ((a, b), (b, a)))
            depth = min(depth, overlap)
    return -depth


def _segment_distance(p: tuple[float, float], s0: tuple[float, float], s1: tuple[float, float]) -> float:
    dx, dy = s1[0] - s0[0], s1[1] - s0[1]
    ll = dx * dx + dy * dy
    t = 0.0 if ll == 0.0 else max(0.0, min(1.0, ((p[0] - s0[0]) * dx + (p[1] - s0[1]) * dy) / ll))
    return math.hypot(p[0] - s0[0] - t * dx, p[1] - s0[1] - t * dy)


def _rect_point_distance(b: Box, x: float, y: float) -> float:
    return math.hypot(max(b[0] - x, 0.0, x - b[1]), max(b[2] - y, 0.0, y - b[3]))
