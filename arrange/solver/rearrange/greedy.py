"""The baseline a chess robot uses to reset a board: chains in dependency order, one buffer per cycle, nearest first.

The rule, step by step (ties always go to the lowest index):

1. Who stays: an item standing on a `fill` spot where it may end stays there.
2. Fill the other `fill` spots: repeatedly take the closest pair (item, empty fill spot) among the items that do
   not stay and the fill spots not yet given, where the item may end on the spot (distance from the item's
   position to the spot).
3. Every other item that may end where it stands stays; the rest (free items, items on `keep_empty` spots or on
   spots of another type) go to the closest spot where they may end that is no `fill` spot and not yet given,
   again closest pair first.
4. Order: a move is ready when its destination is empty. From where the arm is, do the ready move whose item is
   nearest; when moves remain but none is ready, every remaining move waits in a cycle: take the remaining item
   nearest the arm to the nearest empty spot it may stand on that is nobody's destination (its buffer), and
   carry it on to its destination once that is empty.

Where steps 1-3 run out of pairs (the nearest-first pairs give an item the only spot another may end on),
the baseline takes instead the assignment of least total distance that gives every item a spot where it may
end and every `fill` spot an item (an item staying where it stands counts 0). Returns None when no such
assignment exists or step 4 finds no buffer. When step 4 finds no buffer
because the moves done first took every spot a cycle could pass through (the nearest-first assignment gives a
free item the last spot of a cycle's type), the baseline starts again with cycles first: while a cycle waits, it
takes the cycle's item nearest the arm to the nearest empty spot it may stand on, another move's destination
included (the item leaves it again before that move is ready), and only then the ready moves; an item with no
such spot (none of its type is free) leaves the buffer to the next nearest. When even that finds no buffer, the
baseline starts once more, cycles first, and where a cycle has no free spot it first moves an item that stays on
a spot the cycle's item may pass through (no `fill` spot) to the nearest empty spot where that item may end and
that is nobody's destination.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from arrange.solver.rearrange.layout import Layout, end_assignment
from arrange.solver.types import Move, Tour


def _closest_pairs(d: np.ndarray, allowed: np.ndarray, rows: list[int], cols: list[int], count: int) -> \
        list[tuple[int, int]] | None:
    """`count` pairs (row, col), closest first, each row and column used once; None if they run out."""
    rows_left, cols_left = list(rows), list(cols)
    out = []
    for _ in range(count):
        if not rows_left or not cols_left:
            return None
        sub = np.where(allowed[np.ix_(rows_left, cols_left)], d[np.ix_(rows_left, cols_left)], np.inf)
        k = int(np.argmin(sub))  # row-major: the lowest row index, then the lowest column, among equal distances
        r, c = divmod(k, len(cols_left))
        if not np.isfinite(sub[r, c]):
            return None
        out.append((rows_left.pop(r), cols_left.pop(c)))
    return out


def greedy_destinations(layout: Layout) -> dict[int, int] | None:
    """Steps 1-3, or the least-distance assignment where they run out: the end spot of every item that moves
    (items left out stay)."""
    return _nearest_first(layout) or _least_distance(layout)


def _least_distance(layout: Layout) -> dict[int, int] | None:
    """Every item to a spot where it may end, every `fill` spot held, least total distance (staying costs 0);
    None when there is no such assignment."""
    p = layout.problem
    s = layout.start_spot
    d = p.d_item_place.copy()
    on = np.flatnonzero(s >= 0)
    d[on, s[on]] = 0.0
    ends = end_assignment(p.may_end, layout.fill, d)
    if ends is None:
        return None
    return {i: q for i, q in enumerate(ends.tolist()) if q != s[i]}


def _nearest_first(layout: Layout) -> dict[int, int] | None:
    """Steps 1-3: closest pairs first; None when they run out."""
    p = layout.problem
    may_end = p.may_end
    s = layout.start_spot
    fill = layout.fill
    d = p.d_item_place
    stays = {i for i in range(layout.n) if s[i] >= 0 and fill[s[i]] and may_end[i, s[i]]}
    taken = {int(s[i]) for i in stays}
    open_fill = [q for q in np.flatnonzero(fill).tolist() if q not in taken]
    movers = [i for i in range(layout.n) if i not in stays]
    pairs = _closest_pairs(d, may_end, movers, open_fill, len(open_fill))
    if pairs is None:
        return None
    dest = dict(pairs)
    rest = [i for i in movers if i not in dest]
    for i in rest:
        if s[i] >= 0 and may_end[i, s[i]]:
            stays.add(i)
    rest = [i for i in rest if i not in stays]
    held = {int(s[i]) for i in stays}
    spots = [q for q in range(layout.m) if not fill[q] and q not in held]
    pairs = _closest_pairs(d, may_end, rest, spots, len(rest))
    if pairs is None:
        return None
    dest.update(pairs)
    return dest


def greedy_plan(layout: Layout) -> Tour | None:
    """The baseline's moves, in order (module docstring)."""
    dest = greedy_destinations(layout)
    if dest is None:
        return None
    return _ordered_somehow(layout, dest)


def least_moves_plan(layout: Layout, penalty: np.ndarray | None = None) -> Tour | None:
    """Not the baseline: another start for the local search. The destinations of least total distance plus
    `pick_cost` per item that moves (staying costs nothing), so that a fill spot goes to an item that must move
    anyway rather than to one that could stay (a captured pawn left in storage while a pawn off its square fills
    it), ordered as the baseline orders its own; None where that finds no plan. `penalty` (items x placeholders)
    adds to the price of ending there (a destination that sent its item through a buffer)."""
    p = layout.problem
    s = layout.start_spot
    d = p.d_item_place + p.pick_cost + (0.0 if penalty is None else penalty)
    on = np.flatnonzero(s >= 0)
    d[on, s[on]] = 0.0
    ends = end_assignment(p.may_end, layout.fill, d)
    if ends is None:
        return None
    return _ordered_somehow(layout, {i: q for i, q in enumerate(ends.tolist()) if q != s[i]})


def _ordered_somehow(layout: Layout, dest: dict[int, int]) -> Tour | None:
    """Step 4's three passes in turn: ready moves first, then cycles first, then cycles first making room."""
    return (_ordered(layout, dest, cycles_first=False) or _ordered(layout, dest, cycles_first=True)
            or _ordered(layout, dest, cycles_first=True, make_room=True))


def why_no_plan(layout: Layout) -> str:
    """Why `greedy_plan` found no plan (asked only when it found none)."""
    if greedy_destinations(layout) is None:
        return "no assignment gives every item a spot where it may end and every fill spot an item"
    return "a cycle of moves found no free spot to pass through"


def _in_cycle(i: int, pending: dict[int, int], holder: dict[int, int]) -> bool:
    """Whether item i's move waits on a chain of waiting moves that comes back to i."""
    seen = {i}
    k = i
    while pending.get(k) in holder:
        k = holder[pending[k]]
        if k == i:
            return True
        if k in seen or k not in pending:
            return False
        seen.add(k)
    return False


def _make_room(layout: Layout, waiting: list[int], holder: dict[int, int], targets: set[int],
               pending: dict[int, int], pick_xy: Callable[[int], np.ndarray]) -> tuple[int, int] | None:
    """The move that frees a buffer for a cycle that has none: an item that stays on a spot no `fill` spot, where a
    waiting item may stand, to the nearest empty spot where it may end that is nobody's destination (it stays
    there); the waiting item nearest the arm first, then the blocker nearest that item. None when there is none."""
    p = layout.problem
    may_stand, may_end = p.may_stand, p.may_end
    for i in waiting:
        here = pick_xy(i)
        blockers = [(q, k) for q, k in holder.items() if k not in pending and may_stand[i, q] and not layout.fill[q]]
        for q, k in sorted(blockers, key=lambda qk: (float(np.linalg.norm(p.place_xy[qk[0]] - here)), qk[0])):
            room = [r for r in range(layout.m) if r not in holder and r not in targets and may_end[k, r]]
            if room:
                at = p.place_xy[q]
                return k, min(room, key=lambda r: (float(np.linalg.norm(p.place_xy[r] - at)), r))
    return None


def _ordered(layout: Layout, dest: dict[int, int], cycles_first: bool, make_room: bool = False) -> Tour | None:
    """Step 4 for the destinations `dest`; None when a cycle finds no buffer (`make_room`: none even after
    moving an item that stays out of the way)."""
    p = layout.problem
    may_stand = p.may_stand
    holder = {int(q): i for i, q in enumerate(layout.start_spot.tolist()) if q >= 0}
    where: dict[int, int] = {i: int(q) for i, q in enumerate(layout.start_spot.tolist()) if q >= 0}
    pending = dict(dest)  # item -> destination still to reach
    arm = np.asarray(p.start, dtype=float)
    moved: set[int] = set()
    tour: list[Move] = []

    def pick_xy(i: int) -> np.ndarray:
        return p.item_xy[i] if i not in moved else p.place_xy[where[i]]

    def move(i: int, q: int) -> None:
        nonlocal arm
        if i in where and holder.get(where[i]) == i:
            del holder[where[i]]
        holder[q] = i
        where[i] = q
        moved.add(i)
        tour.append(Move(i, q))
        arm = p.place_xy[q]

    for _ in range(3 * len(pending) + layout.n + 1):
        if not pending:
            return tuple(tour)
        ready = [i for i in sorted(pending) if pending[i] not in holder]
        cycle = [i for i in sorted(pending) if cycles_first and i not in moved and _in_cycle(i, pending, holder)]
        if ready and not cycle:
            i = min(ready, key=lambda k: (float(np.linalg.norm(pick_xy(k) - arm)), k))
            move(i, pending.pop(i))
            continue
        targets = set() if cycles_first else set(pending.values())
        waiting = sorted(cycle or pending, key=lambda k: (float(np.linalg.norm(pick_xy(k) - arm)), k))
        for i in waiting:
            free = [q for q in range(layout.m) if q not in holder and q not in targets and may_stand[i, q]]
            if free or not cycles_first:
                break
        if not free and make_room:
            aside = _make_room(layout, waiting, holder, set(pending.values()), pending, pick_xy)
            if aside is None:
                return None
            move(*aside)
            continue
        if not free:
            return None
        here = pick_xy(i)
        b = min(free, key=lambda q: (float(np.linalg.norm(p.place_xy[q] - here)), q))
        move(i, b)
    return None  # pragma: no cover - every round moves an item, each at most twice
