"""The directed arc model of the joint assignment-routing problem, independent of any MIP library.

Nodes: every item, one copy of every placeholder per section rank that has an item of its type,
a start and an end node. Arcs: start -> item (first section), carry item -> placeholder copy of
the item's section (same type only), empty placeholder copy (section r) -> item of section r or
r + 1, placeholder copy (last section) -> end. Rows: out(start) = 1, in(end) = 1, in = out = 1 at
every item, in = out at every copy, the copies of one placeholder take at most one item, exactly one
empty arc from each section to the next, no two-cycles item -> placeholder -> same item. Subtours
are removed by cuts x(in(S)) >= 1 for node sets S holding an item but neither start nor end.

Carry and empty moves are separate directed arcs, so an item may be picked right after an item
of the same type was placed (the undirected multi-type model of the paper forbids that).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arrange.problem import Problem
from arrange.solver.separation import min_cut_sets, support_parts
from arrange.solver.types import Move, Tour

KIND_START, KIND_CARRY, KIND_EMPTY, KIND_END = 0, 1, 2, 3


@dataclass(frozen=True)
class Rows:
    """Sparse rows lo <= A x <= hi in CSR form."""

    lower: np.ndarray
    upper: np.ndarray
    starts: np.ndarray
    index: np.ndarray
    value: np.ndarray

    @property
    def count(self) -> int:
        return len(self.lower)


def make_rows(rows: list[tuple[list[int], list[float], float, float]]) -> Rows:
    """Pack (indices, values, lower, upper) rows into CSR arrays."""
    starts = np.zeros(len(rows), dtype=np.int32)
    idx: list[int] = []
    val: list[float] = []
    lo = np.empty(len(rows))
    hi = np.empty(len(rows))
    for k, (ix, vx, a, b) in enumerate(rows):
        starts[k] = len(idx)
        idx.extend(ix)
        val.extend(vx)
        lo[k], hi[k] = a, b
    return Rows(lo, hi, starts, np.asarray(idx, dtype=np.int32), np.asarray(val, dtype=float))


def simple_bound(problem: Problem) -> float:
    """A bound that needs no LP: every item is entered once and carried once, and the tour ends once."""
    dip = np.where(problem.compatible, problem.d_item_place, np.inf)
    enter = np.minimum(problem.d_start_item, problem.d_item_place.min(axis=1))
    return float(dip.min(axis=1).sum() + enter.sum() + problem.d_place_end.min())


class ArcModel:
    """Arcs, costs and base rows of one problem; maps between arc solutions and tours."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        n = problem.n_items
        rank = problem.item_section_rank
        n_ranks = int(rank.max()) + 1
        self.n_ranks = n_ranks
        compat = problem.compatible
        # placeholder copies (p, r) where some item of rank r fits p
        copy_of: dict[tuple[int, int], int] = {}
        copies: list[tuple[int, int]] = []
        for r in range(n_ranks):
            fits = compat[rank == r].any(axis=0)
            for q in np.flatnonzero(fits).tolist():
                copy_of[(q, r)] = len(copies)
                copies.append((q, r))
        self.copies = copies
        self.copy_of = copy_of
        # node ids: items 0..n-1, copies n..n+c-1, start, end
        self.n_nodes = n + len(copies) + 2
        self.start_node = n + len(copies)
        self.end_node = self.start_node + 1

        tail: list[int] = []
        head: list[int] = []
        kind: list[int] = []
        cost: list[float] = []
        dsi, dip, dpe = problem.d_start_item, problem.d_item_place, problem.d_place_end
        pxy, ixy = problem.place_xy, problem.item_xy
        for i0 in np.flatnonzero(rank == 0).tolist():
            tail.append(self.start_node)
            head.append(i0)
            kind.append(KIND_START)
            cost.append(float(dsi[i0]))
        for i in range(n):
            for p0 in np.flatnonzero(compat[i]).tolist():
                tail.append(i)
                head.append(n + copy_of[(p0, int(rank[i]))])
                kind.append(KIND_CARRY)
                cost.append(float(dip[i, p0]))
        for c, (p, r) in enumerate(copies):
            targets = np.flatnonzero((rank == r) | (rank == r + 1))
            d = np.sqrt(((ixy[targets] - pxy[p]) ** 2).sum(axis=1))
            for j, dj in zip(targets.tolist(), d.tolist(), strict=True):
                tail.append(n + c)
                head.append(j)
                kind.append(KIND_EMPTY)
                cost.append(float(dj))
            if r == n_ranks - 1:
                tail.append(n + c)
                head.append(self.end_node)
                kind.append(KIND_END)
                cost.append(float(dpe[p]))
        self.tail = np.asarray(tail, dtype=np.int64)
        self.head = np.asarray(head, dtype=np.int64)
        self.kind = np.asarray(kind, dtype=np.int8)
        self.cost = np.asarray(cost, dtype=float)
        self.n_arcs = len(cost)
        self.arc_index = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(self.tail, self.head, strict=True))}
        self.rows = self._base_rows()

    # --- rows --------------------------------------------------------------
    def _base_rows(self) -> Rows:
        n = self.problem.n_items
        out_arcs: list[list[int]] = [[] for _ in range(self.n_nodes)]
        in_arcs: list[list[int]] = [[] for _ in range(self.n_nodes)]
        for k in range(self.n_arcs):
            out_arcs[self.tail[k]].append(k)
            in_arcs[self.head[k]].append(k)
        rows: list[tuple[list[int], list[float], float, float]] = []
        rows.append((out_arcs[self.start_node], [1.0] * len(out_arcs[self.start_node]), 1.0, 1.0))
        rows.append((in_arcs[self.end_node], [1.0] * len(in_arcs[self.end_node]), 1.0, 1.0))
        for i in range(n):
            rows.append((in_arcs[i], [1.0] * len(in_arcs[i]), 1.0, 1.0))
            rows.append((out_arcs[i], [1.0] * len(out_arcs[i]), 1.0, 1.0))
        for c in range(len(self.copies)):
            v = n + c
            rows.append((in_arcs[v] + out_arcs[v], [1.0] * len(in_arcs[v]) + [-1.0] * len(out_arcs[v]), 0.0, 0.0))
        by_place: dict[int, list[int]] = {}
        for c, (p, _) in enumerate(self.copies):
            by_place.setdefault(p, []).extend(in_arcs[n + c])
        for p in sorted(by_place):
            if len(by_place[p]) > 1:
                rows.append((by_place[p], [1.0] * len(by_place[p]), 0.0, 1.0))
        rank = self.problem.item_section_rank
        for r in range(self.n_ranks - 1):
            step = [k for k in range(self.n_arcs) if self.kind[k] == KIND_EMPTY
                    and self.copies[self.tail[k] - n][1] == r and rank[self.head[k]] == r + 1]
            rows.append((step, [1.0] * len(step), 1.0, 1.0))
        # two-cycles: carry i -> copy, empty copy -> i
        for k in range(self.n_arcs):
            if self.kind[k] == KIND_CARRY:
                back = self.arc_index.get((int(self.head[k]), int(self.tail[k])))
                if back is not None:
                    rows.append(([k, back], [1.0, 1.0], 0.0, 1.0))
        return make_rows(rows)

    def cut_row(self, node_set: np.ndarray) -> tuple[list[int], list[float], float, float]:
        """The subtour cut x(in(S)) >= 1 for a node set S (boolean mask over nodes)."""
        arcs = np.flatnonzero(node_set[self.head] & ~node_set[self.tail])
        return (arcs.tolist(), [1.0] * len(arcs), 1.0, np.inf)

    # --- solutions ---------------------------------------------------------
    def components(self, x: np.ndarray, threshold: float = 0.5) -> list[np.ndarray]:
        """Node sets of the weakly connected parts of the support of x that hold an item but miss start and end."""
        on = x > threshold
        return support_parts(self.n_nodes, self.tail[on], self.head[on], (self.start_node, self.end_node),
                             members=self.problem.n_items)

    def x_to_tour(self, x: np.ndarray) -> Tour | None:
        """Follow the arcs from start; None when x is not one path through every item."""
        n = self.problem.n_items
        on = np.flatnonzero(x > 0.5)
        succ = {int(self.tail[k]): int(self.head[k]) for k in on}
        tour: list[Move] = []
        node = succ.get(self.start_node)
        for _ in range(n):
            if node is None or not 0 <= node < n:
                return None
            copy = succ.get(node)
            if copy is None or not n <= copy < self.start_node:
                return None
            tour.append(Move(node, self.copies[copy - n][0]))
            node = succ.get(copy)
        if node != self.end_node or len({m.item for m in tour}) != n:
            return None
        return tuple(tour)

    def separate(self, x: np.ndarray, tol: float = 1e-6, max_cuts: int = 200, mincut: bool = True) -> list[np.ndarray]:
        """Violated subtour cuts for x: parts of the support, then (with `mincut`) exact min cuts start -> item."""
        sets = self.components(x, threshold=tol)
        if sets or not mincut:
            return sets[:max_cuts]
        on = x > tol
        return min_cut_sets(self.n_nodes, self.tail[on], self.head[on], x[on], self.start_node, 1.0 - 1e-6, max_cuts,
                            directed=True, sinks=self.problem.n_items)
