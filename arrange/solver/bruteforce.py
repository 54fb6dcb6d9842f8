"""Exhaustive branch and bound over item orders and placeholder choices, for tiny problems (tests)."""

from __future__ import annotations

import math

import numpy as np

from arrange.problem import Problem
from arrange.solver.types import Move, SolverError, Tour

MAX_ITEMS = 8


def bruteforce_tour(problem: Problem) -> tuple[Tour, float]:
    """The optimal tour and its cost by depth-first enumeration with a simple lower bound."""
    n, m = problem.n_items, problem.n_placeholders
    if n > MAX_ITEMS:
        raise SolverError(f"bruteforce: {n} items is too many (at most {MAX_ITEMS})")
    dip = problem.d_item_place.tolist()
    dsi = problem.d_start_item.tolist()
    dpe = problem.d_place_end.tolist()
    pp = problem.place_xy
    it = problem.item_xy
    dpi = np.sqrt(((pp[:, None, :] - it[None, :, :]) ** 2).sum(axis=2)).tolist()
    compat = [[p for p in range(m) if problem.compatible[i, p]] for i in range(n)]
    rank = problem.item_section_rank.tolist()
    carry_min = [min(dip[i][p] for p in compat[i]) for i in range(n)]
    enter_min = [min(min(dsi[i], min(dpi[p][i] for p in range(m))), math.inf) for i in range(n)]
    end_min = min(dpe)

    best_cost = math.inf
    best: list[Move] = []
    path: list[Move] = []
    moved = [False] * n
    used = [False] * m

    def rest_bound(skip: int) -> float:
        return sum(carry_min[j] + enter_min[j] for j in range(n) if not moved[j] and j != skip)

    def dfs(depth: int, last_p: int, cost: float, cur_rank: int) -> None:
        nonlocal best_cost, best
        if depth == n:
            total = cost + dpe[last_p]
            if total < best_cost - 1e-12:
                best_cost = total
                best = list(path)
            return
        open_rank = min(rank[j] for j in range(n) if not moved[j])
        for i in range(n):
            if moved[i] or rank[i] != open_rank:
                continue
            leg = dsi[i] if last_p < 0 else dpi[last_p][i]
            moved[i] = True
            lb_rest = rest_bound(-1) + end_min
            for p in compat[i]:
                if used[p]:
                    continue
                c = cost + leg + dip[i][p]
                if c + lb_rest >= best_cost - 1e-12:
                    continue
                used[p] = True
                path.append(Move(i, p))
                dfs(depth + 1, p, c, open_rank)
                path.pop()
                used[p] = False
            moved[i] = False

    dfs(0, -1, 0.0, 0)
    return tuple(best), best_cost
