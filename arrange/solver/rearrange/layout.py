"""What a rearrangement problem says before any move: who stands where, who must move, where each may go.

Shared by the rearrangement solvers (never by the checker). Distances: an item is picked at its `pos`
the first time and at its placeholder's centre after that, so every event has a fixed position.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from arrange.problem import ANY_TYPE, Problem


@dataclass(frozen=True)
class Layout:
    """The start state and the rules of one problem, as arrays."""

    problem: Problem

    @cached_property
    def n(self) -> int:
        return self.problem.n_items

    @cached_property
    def m(self) -> int:
        return self.problem.n_placeholders

    @cached_property
    def start_spot(self) -> np.ndarray:
        """(n,) the placeholder item i stands on at the start, -1 when it lies free."""
        return np.array([-1 if it.at is None else it.at for it in self.problem.items], dtype=np.int64)

    @cached_property
    def occupant(self) -> np.ndarray:
        """(m,) the item standing on placeholder q at the start, -1 when it is empty."""
        occ = np.full(self.m, -1, dtype=np.int64)
        for i, q in enumerate(self.start_spot.tolist()):
            if q >= 0:
                occ[q] = i
        return occ

    @cached_property
    def fill(self) -> np.ndarray:
        return np.array([ph.fill for ph in self.problem.placeholders], dtype=bool)

    @cached_property
    def keep_empty(self) -> np.ndarray:
        return np.array([ph.keep_empty for ph in self.problem.placeholders], dtype=bool)

    @cached_property
    def can_stay(self) -> np.ndarray:
        """(n,) item i may end where it stands without moving."""
        s = self.start_spot
        ok = s >= 0
        out = np.zeros(self.n, dtype=bool)
        out[ok] = self.problem.may_end[np.flatnonzero(ok), s[ok]]
        return out

    @cached_property
    def d_pp(self) -> np.ndarray:
        """(m, m) distances between placeholders."""
        xy = self.problem.place_xy
        return np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=2))

    @cached_property
    def d_pi(self) -> np.ndarray:
        """(m, n) distance from placeholder q to item i's first pick (its `pos`)."""
        return self.problem.d_item_place.T

    @cached_property
    def d_start_place(self) -> np.ndarray:
        return np.sqrt(((self.problem.place_xy - np.asarray(self.problem.start)) ** 2).sum(axis=1))

    def infeasible_reason(self) -> str | None:
        """A reason no move sequence can exist that needs no search: a `fill` spot no item may end on, more
        `fill` spots than items, or no assignment of the items to end spots (every `fill` spot held)."""
        p = self.problem
        may_end = p.may_end
        fill = np.flatnonzero(self.fill)
        for q in fill.tolist():
            if not may_end[:, q].any():
                t = p.placeholders[q].type
                return f"fill placeholder {q} (type {t!r}) can hold no item: no item may end there"
        if len(fill) > self.n:
            return f"{len(fill)} fill placeholders but only {self.n} items"
        typed = Counter(p.placeholders[q].type for q in fill.tolist() if p.placeholders[q].type != ANY_TYPE)
        have = Counter(it.type for it in p.items)
        for t, k in sorted(typed.items()):
            if k > have[t]:
                return f"{k} fill placeholders of type {t!r} but only {have[t]} items of that type"
        if end_assignment(may_end, self.fill, np.zeros(may_end.shape)) is None:
            return "no assignment puts every item on a placeholder where it may end with every fill placeholder held"
        if self.free_spots_at_start == 0 and not self.can_stay.all():
            return "every placeholder is occupied at the start, so no item can move, but some item must"
        return None

    @cached_property
    def free_spots_at_start(self) -> int:
        return int((self.occupant < 0).sum())

    def simple_bound(self) -> float:
        """A bound every plan meets, known before any search: each item that may not stay is carried at least
        once, from its `pos` to its nearest other placeholder, for `pick_cost` each; the arm reaches some item
        from the start and ends from some placeholder."""
        must = np.flatnonzero(~self.can_stay)
        if len(must) == 0:
            return 0.0
        d = self.d_pi[:, must].copy()
        own = self.start_spot[must]
        on_spot = own >= 0
        d[own[on_spot], np.flatnonzero(on_spot)] = np.inf
        p = self.problem
        return float(len(must) * p.pick_cost + d.min(axis=0).sum() + p.d_start_item.min() + p.d_place_end.min())


def end_assignment(may_end: np.ndarray, fill: np.ndarray, d: np.ndarray) -> np.ndarray | None:
    """Each item's end placeholder in an assignment of every item to a distinct placeholder it may end on that
    covers every fill spot, of least total `d` (non-negative); None when there is none. A rectangular
    assignment: each fill spot held is worth more than all the distance an assignment can carry, a forbidden
    pair costs more than all of them."""
    from arrange.solver.linalg import linear_assignment

    n, m = may_end.shape
    worth = 1.0 + float(d.sum())
    cost = np.where(may_end, d, 4.0 * worth * (m + 1)) - worth * fill[None, :]
    rows, cols = linear_assignment(cost)
    if len(rows) < n or not may_end[rows, cols].all() or int(fill[cols].sum()) < int(fill.sum()):
        return None
    return cols[np.argsort(rows)]
