"""The problem a round solves, from perceived pieces and a scene's slots, with a clear error when perception
cannot support one.

Works on `Pieces` (world xy + type) and the scene's slots only; no simulator data. The scene tasks choose which
of these a round uses (`Task.plan_problem`).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from arrange.perceived import NothingToMove, PerceptionError, Piece, Pieces
from arrange.problem import ANY_TYPE, Item, Placeholder, Problem, ProblemError
from arrange.scenes.common import slot_of
from arrange.scenes.spec import SceneSpec, Slot
from arrange.scenes.task import Region, Selector


@dataclass(frozen=True)
class PerceivedProblem:
    """A problem built from perception, with the pieces that became its items (in item order)."""

    problem: Problem
    items: tuple[Piece, ...]
    slot_indices: tuple[int, ...]  # placeholder k is spec.slots[slot_indices[k]]
    already_placed: tuple[str, ...]  # slots that already hold an object of their type (left out)
    notes: tuple[str, ...] = ()  # what the problem leaves out of the target, and why


def problem_from_pieces(spec: SceneSpec, pieces: Pieces, section: int = 0, skip_placed: bool = True,
                        region: Region | None = None, select: Selector | None = None) -> PerceivedProblem:
    """The problem for a plan: perceived pieces are the items, free slots the placeholders.

    Pieces already standing in a slot of their type (and those slots) are left out when `skip_placed`;
    `region` ((x0, x1), (y0, y1)) keeps only pieces inside it (the conveyor's pick window; unknown
    blobs farther than 3 cm outside it are ignored). `select(item_xy, item_types) -> indices` picks
    the items to move when there are more than slots (a scene task's `selector`, e.g. chess with the whole
    set scattered for a partial target). Raises PerceptionError naming the cause when a
    plan cannot be made: unknown objects, a type the scene does not have, or more pieces of a type
    than free slots for it.
    """
    _require_known(pieces, region)  # with a region only blobs in or near it stop this plan (upstream: later)
    slots = list(spec.slots)
    placed_slots: set[int] = set()
    items: list[Piece] = []
    for p in pieces.pieces:
        _require_kind(spec, p)
        k = slot_of(p.xy, p.z, slots)
        if skip_placed and k is not None and slots[k].type == p.type and k not in placed_slots:
            placed_slots.add(k)
            continue
        if region is not None and not _inside(p.xy, region):
            continue
        items.append(p)
    free = [k for k in range(len(slots)) if k not in placed_slots]
    if select is not None and items:
        keep = select([p.xy for p in items], [p.type for p in items])
        items = [items[k] for k in sorted(set(keep))]
    need = Counter(p.type for p in items)
    have = Counter(slots[k].type for k in free)
    short = {t: (n, have.get(t, 0)) for t, n in need.items() if n > have.get(t, 0)}
    if short:
        what = ", ".join(f"{n} x {t} but {h} free slot(s)" for t, (n, h) in sorted(short.items()))
        raise PerceptionError(f"cannot plan: more pieces than free slots ({what})")
    if not items:
        raise NothingToMove("cannot plan: perception found no object to move")
    prob = spec.problem([p.xy for p in items], [p.type for p in items], [section] * len(items),
                        slot_indices=free)
    return PerceivedProblem(prob, tuple(items), tuple(free), tuple(slots[k].name for k in sorted(placed_slots)))


def rearrangement_from_pieces(spec: SceneSpec, pieces: Pieces, pick_cost: float = 0.0,
                              region: Region | None = None, fill: Mapping[str, int] | None = None,
                              around_unknown: bool = True) -> PerceivedProblem:
    """The rearrangement problem of one frame: every perceived piece is an item, standing `at` the slot that
    holds it (or free where it lies), every slot of `spec` a placeholder with its type and flags; with `region`,
    pieces in no slot count only inside it (the conveyor's pick window). `fill` {type: n}: n slots of that type
    must end full (those already holding such a piece first, then in slot order), on top of the slots' own
    `fill` flags. With `around_unknown`, blobs perception could not classify (an object lying on its side) do not
    stop the plan: the slots they lie in are left out of it, so that nothing is put down on them (else they raise
    UnknownObjects). Raises NothingToMove when the pieces already stand where the slots allow them to end (every
    `fill` slot held, every `keep_empty` slot empty, nothing left free), PerceptionError for unknown types."""
    if not around_unknown:
        _require_known(pieces, region)
    blocked = {k for u in pieces.unknown for k, s in enumerate(spec.slots) if s.covers(u.xy, 0.01)}
    keep = [k for k in range(len(spec.slots)) if k not in blocked]
    slots = [spec.slots[k] for k in keep]
    held: dict[int, Piece] = {}
    items: list[Item] = []
    used: list[Piece] = []
    spot = [slot_of(p.xy, p.z, slots) for p in pieces.pieces]
    # two pieces read in one slot (one pushed against the other): the one nearer its centre holds it, the other
    # stands free and must move
    for p, k in zip(pieces.pieces, spot, strict=True):
        if k is None:
            continue
        d = math.hypot(p.xy[0] - slots[k].pos[0], p.xy[1] - slots[k].pos[1])
        rival = held.get(k)
        if rival is None or d < math.hypot(rival.xy[0] - slots[k].pos[0], rival.xy[1] - slots[k].pos[1]):
            held[k] = p
    for p, k in zip(pieces.pieces, spot, strict=True):
        _require_kind(spec, p)
        if k is not None and held[k] is not p:
            k = None
        if k is None and region is not None and not _inside(p.xy, region):
            continue
        items.append(Item((float(p.xy[0]), float(p.xy[1])), p.type, 0, k))
        used.append(p)
    if not items:
        raise NothingToMove("cannot plan: perception found no object")
    # a target spot of a type with too few pieces (one was lost) cannot be filled: fill what can be, say so; the
    # spots that hold such a piece already keep theirs (dropping one would move its piece to an empty one)
    have = Counter(it.type for it in items)
    must = [s.fill for s in slots]

    def own_first(spots: Iterable[int], t: str) -> list[int]:
        return sorted(spots, key=lambda k: (not (k in held and held[k].type == t), k))

    for t, n in (fill or {}).items():
        mine = own_first((k for k, s in enumerate(slots) if s.type == t and not s.keep_empty), t)
        for k in mine[:n]:
            must[k] = True
    notes = []
    for t in sorted({s.type for s, f in zip(slots, must, strict=True) if f and s.type != ANY_TYPE}):
        spots = own_first((k for k, (s, f) in enumerate(zip(slots, must, strict=True)) if f and s.type == t), t)
        for k in sorted(spots[have[t]:]):
            must[k] = False
            notes.append(f"{slots[k].name} cannot be filled: no {t} left to put there")
    notes += [f"{spec.slots[k].name} is left out: an unknown object lies there" for k in sorted(blocked)]
    done = all(it.at is not None and _may_end(slots[it.at], it.type) for it in items) and all(
        (not f or k in held) and (not s.keep_empty or k not in held) for k, (s, f) in enumerate(zip(slots, must,
                                                                                                   strict=True)))
    if done:
        raise NothingToMove("cannot plan: perception found no object to move" + "".join(f"; {n}" for n in notes))
    phs = [Placeholder((s.pos[0], s.pos[1]), s.type, f, s.keep_empty) for s, f in zip(slots, must, strict=True)]
    try:
        prob = Problem(tuple(items), tuple(phs), spec.start, spec.end, spec.name, pick_cost=pick_cost)
    except ProblemError as e:
        raise PerceptionError(f"cannot plan: {e}") from None
    return PerceivedProblem(prob, tuple(used), tuple(keep), tuple(slots[k].name for k in sorted(held)), tuple(notes))


def _require_kind(spec: SceneSpec, p: Piece) -> None:
    if p.type not in spec.kinds:
        raise PerceptionError(f"cannot plan: perceived a {p.type!r} at ({p.xy[0]:.3f}, {p.xy[1]:.3f}) m, "
                              f"but scene {spec.name!r} has only {sorted(spec.kinds)}")


def _inside(xy: tuple[float, float], region: Region) -> bool:
    return region[0][0] <= xy[0] <= region[0][1] and region[1][0] <= xy[1] <= region[1][1]


def _require_known(pieces: Pieces, region: Region | None) -> None:
    """UnknownObjects for blobs that can stop a plan: any, or with `region` those in it or within 3 cm."""
    if region is None:
        pieces.require_known()
        return
    m = 0.03
    near = tuple(u for u in pieces.unknown if region[0][0] - m <= u.xy[0] <= region[0][1] + m
                 and region[1][0] - m <= u.xy[1] <= region[1][1] + m)
    Pieces(pieces.pieces, near).require_known()


def _may_end(slot: Slot, item_type: str) -> bool:
    return not slot.keep_empty and slot.type in (item_type, ANY_TYPE)
