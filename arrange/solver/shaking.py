"""The paper's exhaustive comparison solver ("shaking").

Enumerate every item order that respects the sections (the product of n_s!),
choose the placeholders for each order by a rectangular linear assignment
problem (row k, placeholder p costs d(item_k, p) + d(p, item_k+1), the last row
leading to `end`), and keep the best. With `prune`, orders are enumerated depth
first and a branch is skipped when a Lagrangian assignment bound (row minima
with placeholder prices from the LP dual of a relaxed assignment) cannot beat
the best tour found.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator

import numpy as np
from scipy.optimize import linear_sum_assignment, linprog

from arrange.problem import Problem
from arrange.solver.greedy import greedy_tour
from arrange.solver.stats import ShakingStats
from arrange.solver.types import Move, SolverError, Tour

BIG = 1e9


def order_count(problem: Problem) -> int:
    """Number of section-respecting item orders: the product of n_s! over sections."""
    sizes = np.bincount(problem.item_section_rank)
    return math.prod(math.factorial(int(s)) for s in sizes)


class _Costs:
    """Distance tables shared by both enumeration modes."""

    def __init__(self, problem: Problem) -> None:
        n = problem.n_items
        self.n = n
        self.rank = problem.item_section_rank
        self.groups = [np.flatnonzero(self.rank == r) for r in range(len(problem.sections))]
        self.dsi = problem.d_start_item
        self.carry = np.where(problem.compatible, problem.d_item_place, BIG)  # (n, m)
        d_pi = np.sqrt(((problem.place_xy[:, None, :] - problem.item_xy[None, :, :]) ** 2).sum(axis=2))
        self.empty = np.concatenate([d_pi, problem.d_place_end[:, None]], axis=1)  # (m, n+1); col n = end

    def assign(self, order: np.ndarray) -> tuple[float, np.ndarray]:
        """The best placeholders for a fixed order: (cost, placeholder per position)."""
        nxt = np.empty_like(order)
        nxt[:-1] = order[1:]
        nxt[-1] = self.n
        c = self.carry[order] + self.empty[:, nxt].T
        rows, cols = linear_sum_assignment(c)
        return float(self.dsi[order[0]] + c[rows, cols].sum()), cols


def _orders(groups: list[np.ndarray]) -> Iterator[np.ndarray]:
    for parts in itertools.product(*(itertools.permutations(g.tolist()) for g in groups)):
        yield np.fromiter(itertools.chain.from_iterable(parts), dtype=np.int64)


def shaking_tour(
    problem: Problem, max_orders: int = 2_000_000, prune: bool = False
) -> tuple[Tour, float, ShakingStats]:
    """The optimal tour by enumerating section-respecting orders; refuses more than `max_orders` orders."""
    count = order_count(problem)
    if count > max_orders:
        raise SolverError(
            f"shaking: {count:,} section-respecting item orders exceed the limit of {max_orders:,}; "
            "raise it with --max-orders (or ShakingParams.max_orders) or use --method mip"
        )
    costs = _Costs(problem)
    if prune:
        return _pruned(problem, costs, count)
    best_cost = math.inf
    best_order = best_cols = None
    for order in _orders(costs.groups):
        c, cols = costs.assign(order)
        if c < best_cost - 1e-12:
            best_cost, best_order, best_cols = c, order, cols
    assert best_order is not None and best_cols is not None
    tour = tuple(Move(int(i), int(p)) for i, p in zip(best_order, best_cols, strict=True))
    return tour, best_cost, ShakingStats(count, count)


def _prices(costs: _Costs, succ_min: np.ndarray) -> np.ndarray:
    """Placeholder prices u >= 0 from the LP dual of the relaxed assignment (rows: items)."""
    n, m = succ_min.shape
    # minimise sum c x  s.t. each row exactly once (==), each column at most once (<=)
    c = succ_min.ravel()
    a_eq = np.zeros((n, n * m))
    for i in range(n):
        a_eq[i, i * m:(i + 1) * m] = 1.0
    a_ub = np.zeros((m, n * m))
    for p in range(m):
        a_ub[p, p::m] = 1.0
    res = linprog(c, A_ub=a_ub, b_ub=np.ones(m), A_eq=a_eq, b_eq=np.ones(n), bounds=(0, 1), method="highs")
    if res.status != 0:
        return np.zeros(m)
    return np.maximum(0.0, -np.asarray(res.ineqlin.marginals))


def _pruned(problem: Problem, costs: _Costs, count: int) -> tuple[Tour, float, ShakingStats]:
    n = costs.n
    rank = costs.rank
    last_rank = int(rank.max())
    # allowed successors of each item: same section, next section, or end after the last section
    allowed = np.zeros((n, n + 1), dtype=bool)
    for i in range(n):
        allowed[i, :n] = (rank == rank[i]) | (rank == rank[i] + 1)
        allowed[i, i] = False
        allowed[i, n] = rank[i] == last_rank
    # row cost with an unknown successor: d(i, p) + min over allowed successors d(p, j)
    emp = costs.empty
    succ_min = np.full((n, emp.shape[0]), BIG)
    for i in range(n):
        succ_min[i] = costs.carry[i] + emp[:, allowed[i]].min(axis=1)
    init = np.array([mv.item for mv in greedy_tour(problem)], dtype=np.int64)
    u = _prices(costs, np.minimum(_order_rows(costs, init), BIG))
    # M[i, j] = min_p carry(i, p) + empty(p, j) + u_p ; R[i] = min over allowed successors
    pair = costs.carry[:, :, None] + emp[None, :, :] + u[None, :, None]  # (n, m, n+1)
    mm = pair.min(axis=1)
    mm[~allowed] = math.inf
    r = mm.min(axis=1)
    usum = float(u.sum())
    dsi = costs.dsi

    best_cost, best_cols = costs.assign(init)
    best_order = init
    nodes = 0
    assignments = 1
    groups = [set(g.tolist()) for g in costs.groups]
    order: list[int] = []

    def dfs(grp: int, remaining: set[int], prefix: float, rest: float) -> None:
        # prefix: exact Lagrangian rows up to the second-to-last placed item; rest: R of unplaced
        nonlocal best_cost, best_order, best_cols, nodes, assignments
        nodes += 1
        if not remaining:
            if grp + 1 < len(groups):
                dfs(grp + 1, set(groups[grp + 1]), prefix, rest)
                return
            bound = prefix + mm[order[-1], n] - usum
            if bound >= best_cost - 1e-12:
                return
            arr = np.array(order, dtype=np.int64)
            c, cols = costs.assign(arr)
            assignments += 1
            if c < best_cost - 1e-12:
                best_cost, best_order, best_cols = c, arr, cols
            return
        last = order[-1] if order else -1
        cand = sorted(remaining, key=lambda j: dsi[j] if last < 0 else mm[last, j])
        for j in cand:
            step = dsi[j] if last < 0 else mm[last, j]
            np_prefix = prefix + step
            np_rest = rest - r[j]
            if np_prefix + r[j] + np_rest - usum >= best_cost - 1e-12:
                continue
            order.append(j)
            remaining.discard(j)
            dfs(grp, remaining, np_prefix, np_rest)
            remaining.add(j)
            order.pop()

    dfs(0, set(groups[0]), 0.0, float(r.sum()))
    tour = tuple(Move(int(i), int(p)) for i, p in zip(best_order, best_cols, strict=True))
    return tour, best_cost, ShakingStats(count, assignments, nodes)


def _order_rows(costs: _Costs, order: np.ndarray) -> np.ndarray:
    """The assignment rows of a fixed order, re-indexed by item: row i = d(i, p) + d(p, successor of i)."""
    nxt = np.empty_like(order)
    nxt[:-1] = order[1:]
    nxt[-1] = costs.n
    rows = np.empty_like(costs.carry)
    rows[order] = costs.carry[order] + costs.empty[:, nxt].T
    return rows
