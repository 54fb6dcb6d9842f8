"""The paper's greedy baseline: nearest item of the current section, nearest free placeholder of its type."""

from __future__ import annotations

import numpy as np

from arrange.problem import Problem
from arrange.solver.types import Move, Tour


def greedy_tour(problem: Problem) -> Tour:
    """From the current point take the nearest unmoved item of the lowest open section,
    put it into the nearest free same-type placeholder, repeat; ties go to the lowest index."""
    items, places = problem.item_xy, problem.place_xy
    rank = problem.item_section_rank
    compat = problem.compatible
    dip = problem.d_item_place
    moved = np.zeros(problem.n_items, dtype=bool)
    free = np.ones(problem.n_placeholders, dtype=bool)
    here = np.asarray(problem.start, dtype=float)
    tour: list[Move] = []
    for _ in range(problem.n_items):
        open_rank = rank[~moved].min()
        cand = np.flatnonzero(~moved & (rank == open_rank))
        d = np.sqrt(((items[cand] - here) ** 2).sum(axis=1))
        i = int(cand[int(np.argmin(d))])  # argmin returns the first (lowest index) minimum
        pc = np.flatnonzero(free & compat[i])
        p = int(pc[int(np.argmin(dip[i, pc]))])
        tour.append(Move(i, p))
        moved[i] = True
        free[p] = False
        here = places[p]
    return tuple(tour)
