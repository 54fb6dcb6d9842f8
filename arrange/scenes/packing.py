"""The packing scene: N objects of K classes scattered on the table, a tray of typed compartments; its task.

Every class has at least 2 objects (a random split of N) and 1..3 spare compartments (drawn
per class, configurable). The tray is placed at random so that every compartment centre is
0.30 to 0.60 m from the arm base and clear of the rest point; the objects lie 0.25 to 0.75 m
from the base with x >= 0, not on the tray nor within 3 cm of it.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from arrange.perceived import Piece, Pieces, UnknownObject
from arrange.problem import ANY_TYPE
from arrange.scenes import kinds as K
from arrange.scenes import tray
from arrange.scenes.common import (
    SceneError,
    check_int,
    check_range,
    scatter,
    seed_label,
    slot_holders,
    slot_of,
    split_counts,
)
from arrange.scenes.problems import PerceivedProblem, problem_from_pieces, rearrangement_from_pieces
from arrange.scenes.rig import MIN_REACH, TRAY_PICK_COST
from arrange.scenes.spec import REST_XY, ObjectPose, SceneObject, SceneSpec, Slot
from arrange.scenes.task import Reading, Selector, Stage

if TYPE_CHECKING:
    from arrange.runs import DemoConfig


@dataclass(frozen=True)
class Config:
    """Packing scene settings (lengths in m)."""

    n_objects: int = 12
    n_classes: int = 4
    classes: tuple[str, ...] = K.PACK_CLASSES  # the classes drawn from
    rows: tuple[int, int] = (3, 5)  # tray rows, drawn in this range
    spares: tuple[int, int] = (1, 3)  # spare compartments per class, drawn in this range
    r_min: float = 0.25
    r_max: float = 0.75
    x_min: float = 0.0
    tray_r: tuple[float, float] = (0.30, 0.60)  # distance range of every compartment centre
    resort: int = 0  # objects that start in a compartment of another class (then the tray has a staging cell)
    occupancy: bool = False  # plan with every object where it stands (a staging cell and an outbox are added)
    tray_clearance: float = 0.03  # objects' footprints keep this far from the tray
    rest_clearance: float = 0.05  # the tray keeps this far from the rest point
    min_dist: float = 0.065
    random_yaw: bool = True

    def __post_init__(self) -> None:
        c = "packing.Config"
        check_int(c, "n_classes", self.n_classes, 1, len(K.PACK_CLASSES))
        check_int(c, "n_objects", self.n_objects, 2 * self.n_classes, 30)
        if not self.classes or any(x not in K.PACK_KINDS for x in self.classes):
            raise ValueError(f"{c}.classes: expected names from {list(K.PACK_CLASSES)}, got {self.classes!r}")
        if len(set(self.classes)) < self.n_classes:
            raise ValueError(f"{c}.classes: {self.classes!r} has fewer than n_classes={self.n_classes} distinct names")
        _check_pair(c, "rows", self.rows, 1, 8)
        _check_pair(c, "spares", self.spares, 0, 6)
        check_range(c, "r_min", self.r_min, 0.15, 0.85)
        check_range(c, "r_max", self.r_max, self.r_min, 0.9)
        check_range(c, "x_min", self.x_min, -0.5, 0.6)
        check_range(c, "tray_r[0]", self.tray_r[0], 0.2, 0.8)
        check_range(c, "tray_r[1]", self.tray_r[1], self.tray_r[0], 0.85)
        check_range(c, "tray_clearance", self.tray_clearance, 0.0, 0.2)
        check_range(c, "rest_clearance", self.rest_clearance, 0.0, 0.2)
        check_range(c, "min_dist", self.min_dist, 0.045, 0.2)
        check_int(c, "resort", self.resort, 0, self.n_objects)  # at most every object out of place
        if self.resort and self.n_classes < 2:
            raise ValueError(f"{c}.resort: {self.resort} objects in compartments of another class need at least "
                             f"2 classes, got n_classes={self.n_classes}")


def _check_pair(c: str, name: str, v: tuple[int, int], lo: int, hi: int) -> None:
    if len(v) != 2:
        raise ValueError(f"{c}.{name}: expected (low, high), got {v!r}")
    check_int(c, f"{name}[0]", v[0], lo, hi)
    check_int(c, f"{name}[1]", v[1], v[0], hi)


def draw_classes(rng: np.random.Generator, cfg: Config) -> list[tuple[str, int, int]]:
    """(class, objects, spares) for the drawn classes, in the order of `cfg.classes`."""
    pick = sorted(rng.choice(len(cfg.classes), size=cfg.n_classes, replace=False).tolist())
    names = [cfg.classes[k] for k in pick]
    counts = split_counts(rng, cfg.n_objects, cfg.n_classes, 2, "packing.Config.n_objects")
    spares = rng.integers(cfg.spares[0], cfg.spares[1] + 1, size=cfg.n_classes).tolist()
    return [(n, k, int(s)) for n, k, s in zip(names, counts, spares, strict=True)]


def place_tray(
    rng: np.random.Generator, cells: tuple[tray.Cell, ...], cfg: Config, tries: int = 20000
) -> tuple[float, float]:
    """A random (x0, y0) for cell (0, 0) such that every centre is within `tray_r` and clear of the rest point."""
    rows = 1 + max(c.row for c in cells)
    cols = tray.n_columns(cells)
    lo, hi = cfg.tray_r
    for _ in range(tries):
        x0 = float(rng.uniform(-hi, hi - K.SQUARE * (rows - 1)))
        y0 = float(rng.uniform(-hi, hi - K.SQUARE * (cols - 1)))
        ok = all(lo <= math.hypot(*tray.centre(c, x0, y0)) <= hi for c in cells)
        if ok and x0 >= cfg.x_min and tray.rect_distance(*REST_XY, tray.outline(cells, x0, y0)) >= cfg.rest_clearance:
            return x0, y0
    raise SceneError(
        f"packing.Config: a tray of {rows} rows x {cols} columns does not fit with every compartment "
        f"{lo}..{hi} m from the base; use fewer objects or spares, or more rows"
    )


def sample(rng: np.random.Generator, config: Config | None = None) -> SceneSpec:
    """Draw classes, counts, tray layout and position, and object positions from `rng` only."""
    cfg = config or Config()
    drawn = draw_classes(rng, cfg)
    rows = int(rng.integers(cfg.rows[0], cfg.rows[1] + 1))
    cells = tray.grid([(n, k + s) for n, k, s in drawn], rows)
    if cfg.resort or cfg.occupancy:  # a staging cell (and with occupancy an outbox) after the last column
        cells = tray.extra_cells(cells, staging=True, outbox=cfg.occupancy)
    x0, y0 = place_tray(rng, cells, cfg)
    slots, fixtures = tray.slots_and_fixtures(cells, x0, y0)
    rect = tray.outline(cells, x0, y0)
    types = [n for n, k, _ in drawn for _ in range(k)]
    types = [types[int(i)] for i in rng.permutation(len(types))]
    kinds = {n: K.PACK_KINDS[n] for n, _, _ in drawn}
    radii = [kinds[t].base_width / 2 for t in types]

    def inside(x: float, y: float, r: float) -> bool:
        d = math.hypot(x, y)
        clear = tray.rect_distance(x, y, rect) >= cfg.tray_clearance + r
        return cfg.r_min <= d <= cfg.r_max and x >= cfg.x_min and clear

    pts = scatter(rng, radii, (cfg.x_min, cfg.r_max, -cfg.r_max, cfg.r_max), inside, cfg.min_dist,
                  "packing.Config (objects around the tray)")
    yaws = rng.uniform(-math.pi, math.pi, len(types)) if cfg.random_yaw else np.zeros(len(types))
    objects = [SceneObject(t, (x, y, 0.0), float(a)) for t, (x, y), a in zip(types, pts, yaws, strict=True)]
    extras: dict[str, object] = {"tray_rows": rows, "tray_outline": rect}
    if cfg.resort or cfg.occupancy:
        extras["occupancy"] = True
    if cfg.resort:
        objects, extras["resorted"] = _misplace(rng, objects, slots, cfg.resort)
    return SceneSpec(name="pack", objects=tuple(objects), slots=slots, kinds=kinds, seed=seed_label(rng),
                     fixtures=fixtures, extras=extras)


def _misplace(rng: np.random.Generator, objects: list[SceneObject], slots: tuple[Slot, ...],
              count: int) -> tuple[list[SceneObject], tuple[str, ...]]:
    """Stand `count` objects (drawn) in compartments of other classes (drawn), as a tray left badly sorted.

    Each draw keeps the rest possible (a compartment of another class for every object still to place), so
    the draw fails only when no `count` objects can all stand out of class, and says by how many.
    """
    out = list(objects)
    cells = [s for s in slots if s.type != ANY_TYPE]
    chosen = sorted(int(k) for k in rng.choice(len(out), size=count, replace=False))
    if _out_of_class(out, chosen, cells) < count:
        chosen = _matchable_subset(rng, out, cells, count)
    taken: set[str] = set()
    where = []
    for i, k in enumerate(chosen):
        ob = out[k]
        rest = chosen[i + 1:]
        free = [s for s in cells if s.type != ob.type and s.name not in taken
                and _out_of_class(out, rest, [c for c in cells if c.name not in taken and c.name != s.name])
                == len(rest)]
        s = free[int(rng.integers(len(free)))]  # never empty: a complete matching remains after every draw
        taken.add(s.name)
        where.append(s.name)
        out[k] = SceneObject(ob.type, (s.pos[0], s.pos[1], s.pos[2]), ob.yaw)
    return out, tuple(where)


def _out_of_class(objects: Sequence[SceneObject], chosen: Sequence[int], cells: Sequence[Slot]) -> int:
    """How many of the `chosen` objects can stand at once, each in its own compartment of another class."""
    from arrange.solver.matching import matching_size

    return matching_size(np.array([[c.type != objects[k].type for c in cells] for k in chosen], dtype=bool)
                         .reshape(len(chosen), len(cells)))


def _matchable_subset(rng: np.random.Generator, objects: Sequence[SceneObject], cells: Sequence[Slot],
                      count: int) -> list[int]:
    """`count` objects drawn in a random order, each kept if the kept ones can still all stand out of class."""
    most = _out_of_class(objects, range(len(objects)), cells)
    if most < count:
        have = Counter(o.type for o in objects)
        room = Counter(c.type for c in cells)
        listing = ", ".join(f"{t}: {have[t]} objects, {room[t]} compartments" for t in sorted(room))
        raise SceneError(f"packing.Config.resort: {count} objects cannot all start in compartments of another "
                         f"class; at most {most} of these {len(objects)} can ({listing})")
    kept: list[int] = []
    for k in (int(v) for v in rng.permutation(len(objects))):
        if _out_of_class(objects, [*kept, k], cells) == len(kept) + 1:
            kept.append(k)
            if len(kept) == count:
                break
    return sorted(kept)


@dataclass(frozen=True)
class SlotReading:
    """What stands in each slot (None: empty), pieces in no slot, unknown blobs, doubly read slots."""

    contents: dict[str, str | None]
    outside: tuple[Piece, ...]
    unknown: tuple[UnknownObject, ...]
    conflicts: tuple[str, ...]
    leaning: tuple[tuple[str, Piece], ...] = ()  # (slot name, piece) for pieces whose top leans past LEAN_LIMIT


# a packing object's top is flat: one leaning past this (on a wall, on a neighbour's edge) is not placed; ground
# truth counts 10 degrees as no longer upright, and an upright top reads under 2
LEAN_LIMIT = math.radians(7.0)


def read_slots(pieces: Pieces, slots: Sequence[Slot]) -> SlotReading:
    """Slot name -> perceived class for every slot; a second piece read in one slot is a conflict."""
    contents: dict[str, str | None] = {s.name: None for s in slots}
    outside, conflicts, leaning = [], [], []
    for p in pieces.pieces:
        k = slot_of(p.xy, p.z, slots)
        if k is None:
            outside.append(p)
            continue
        name = slots[k].name
        if contents[name] is not None:
            conflicts.append(f"{name}: {contents[name]} and {p.type}")
            continue
        contents[name] = p.type
        if p.tilt > LEAN_LIMIT:
            leaning.append((name, p))
    return SlotReading(contents, tuple(outside), pieces.unknown, tuple(conflicts), tuple(leaning))


def slot_differences(spec: SceneSpec, contents: dict[str, str | None]) -> tuple[str, ...]:
    """Compartments holding an object of another class, staging cells not empty, and classes with objects left
    unpacked."""
    types = {s.name: s.type for s in spec.slots}
    staging = {s.name for s in spec.slots if s.keep_empty}
    out = [f"{name}: must end empty, holds {t}" if name in staging else f"{name}: takes {types[name]}, holds {t}"
           for name, t in contents.items()
           if t is not None and (name in staging or t not in (types[name], ANY_TYPE) and types[name] != ANY_TYPE)]
    want = Counter(ob.type for ob in spec.objects)
    have = Counter(t for name, t in contents.items() if t is not None and t == types[name])
    out += [f"{t}: {n - have[t]} of {n} not in a {t} compartment" for t, n in sorted(want.items()) if have[t] < n]
    return tuple(out)


@dataclass(frozen=True)
class PackTask:
    """Every object into a compartment of its class (spare compartments stay empty)."""

    spec: SceneSpec

    def target(self) -> dict[str, str | None]:
        return {s.name: (None if s.keep_empty else s.type) for s in self.spec.slots}

    def needed_moves(self) -> int:
        return len(self.spec.objects)

    def stages(self) -> tuple[Stage, ...]:
        return (Stage(0),)

    def by_section(self) -> bool:
        return False

    def selector(self, pieces: Pieces, slots: Sequence[Slot]) -> Selector | None:
        return None

    def plan_problem(self, pieces: Pieces, spec: SceneSpec, stage: Stage) -> PerceivedProblem:
        if self.spec.extras.get("occupancy"):  # objects may stand in the way: plan from where everything stands
            # as many compartments of each class must end full as the scene has objects of it (so far, on a
            # belt); objects beyond that (an intruder) may go to a spare compartment or the outbox
            want = Counter(ob.type for ob in self.spec.objects if ob.section <= stage.section)
            return rearrangement_from_pieces(spec, pieces, pick_cost=TRAY_PICK_COST, region=stage.region, fill=want)
        return problem_from_pieces(spec, pieces, section=stage.section, region=stage.region)

    def read(self, pieces: Pieces) -> Reading:
        rs = read_slots(pieces, self.spec.slots)
        probs = list(slot_differences(self.spec, rs.contents))
        probs += [f"{p.type} outside the tray at ({p.xy[0]:.3f}, {p.xy[1]:.3f})" for p in rs.outside]
        probs += [f"unknown object at ({u.xy[0]:.3f}, {u.xy[1]:.3f}): {u.reason}" for u in rs.unknown]
        probs += [f"compartment {c}" for c in rs.conflicts]
        probs += [f"the {p.type} in {name} leans {math.degrees(p.tilt):.0f} degrees" for name, p in rs.leaning]
        return Reading(dict(rs.contents), not probs, tuple(probs))

    def unsettled(self, pieces: Pieces) -> tuple[tuple[Piece, str], ...]:
        types = {s.name: s.type for s in self.spec.slots}
        return tuple((p, name) for name, p in read_slots(pieces, self.spec.slots).leaning if types[name] == p.type)

    def read_truth(self, poses: Sequence[ObjectPose], extra: Sequence[tuple[str, ObjectPose]] = ()) -> Reading:
        types = [ob.type for ob in self.spec.objects] + [t for t, _ in extra]
        held = slot_holders([*poses, *(p for _, p in extra)], self.spec.slots)
        contents = {name: (None if k is None else types[k]) for name, k in held.items()}
        probs = list(slot_differences(self.spec, contents))
        placed = {k for k in held.values() if k is not None}
        base = len(self.spec.objects)
        for j, (t, p) in enumerate(extra):
            if base + j not in placed:
                probs.append(f"an extra {t} at ({p.pos[0]:.3f}, {p.pos[1]:.3f}) in no compartment"
                             f"{'' if p.upright else ' (not upright)'}")
        return Reading(contents, not probs, tuple(probs))


def demo_config(cfg: DemoConfig) -> Config:
    """The scene settings of a demo run: objects, classes, and how many start in a wrong compartment."""
    return Config(n_objects=cfg.n_objects, n_classes=cfg.n_classes, r_min=MIN_REACH, resort=cfg.resort,
                  occupancy=cfg.occupancy or bool(cfg.faults))
