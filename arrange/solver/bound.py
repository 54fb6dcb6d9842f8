"""Lower bounds for heuristic tours: the LP relaxation with subtour cuts, at any size.

One-type, one-section, n = m problems (`linklp.applies`) use the link LP of `linklp`: an LP over the k nearest
candidate links and the tour's links, the cut loop (`cutloop`) with subtour cuts on fractional answers and
pricing of all n*n links with the LP duals every few rounds, each pricing giving a Lagrangian bound valid for
any duals, so a bound is returned even when the loop stops at the deadline. Other problems (types, spares,
sections) use the directed arc model's LP (`mip.ArcLP`) over all arcs, root only, no branching; its bound is
recomputed from the duals of every optimal solve.
"""

from __future__ import annotations

import math
import time

import numpy as np

from arrange.problem import Problem
from arrange.solver.check import check
from arrange.solver.control import SolveControl
from arrange.solver.cutloop import cut_and_price
from arrange.solver.greedy import greedy_tour
from arrange.solver.linklp import LinkGraph, LinkLP, applies
from arrange.solver.mip import ArcLP
from arrange.solver.model import ArcModel, simple_bound
from arrange.solver.params import BoundParams, SolveParams
from arrange.solver.stats import LPBound
from arrange.solver.types import Tour
from arrange.solver.unique import sorted_unique

__all__ = ["LPBound", "lp_bound"]


def lp_bound(problem: Problem, tour: Tour | None = None, deadline: float | None = None,
             params: BoundParams | None = None, control: SolveControl | None = None) -> LPBound:
    """A valid lower bound from the LP relaxation with subtour cuts, stopping by `deadline`
    (a `time.perf_counter()` value; None: run the cut loop to the end) or at a stop requested through
    `control` (the bound of the last priced duals, still valid)."""
    params = params or BoundParams()
    if tour is not None:
        res = check(problem, tour)
        if not res.feasible:
            raise ValueError(f"tour: infeasible for this problem: {'; '.join(res.errors)}")
    if applies(problem):
        return _link_bound(problem, tour, deadline, params, control)
    return _arc_bound(problem, deadline, params, control)


def _link_bound(problem: Problem, tour: Tour | None, deadline: float | None, params: BoundParams,
                control: SolveControl | None) -> LPBound:
    t0 = time.perf_counter()
    g = LinkGraph(problem)
    n = problem.n_items
    max_add = params.max_add if params.max_add is not None else max(400, n)
    # exact min cuts from the first round up to mincut_first_n items; above, first support components
    # until none is left (a bound that is cheap and close), then min cuts while the time lasts
    mincut = [n <= params.mincut_first_n]
    first = g.tour_links(tour if tour is not None else greedy_tour(problem))
    lp = LinkLP(g, SolveParams(), sorted_unique(np.concatenate([g.candidates(params.k), first])))
    t_price = [5e-8 * g.n_links]  # a pricing's duration (first a guess): stop the cut loop in time for one more

    def price(dual: np.ndarray, add: bool) -> tuple[float, int]:
        tp = time.perf_counter()
        pricing = lp.price(dual)
        t_price[0] = time.perf_counter() - tp
        return pricing.value, lp.add_priced(pricing, max_add) if add else 0

    def escalate() -> bool:
        if mincut[0] or n > params.mincut_max_n:
            return False
        mincut[0] = True  # components are exhausted: go on with exact min cuts
        return True

    unwatch = control.watch(lp.h, "LP bound", mip=False) if control is not None else None
    loop = cut_and_price(lp.h, lambda: g.separate(lp.cols, lp.x(), params.max_cuts, mincut[0]), lp.add_cuts, price,
                         max_rounds=params.max_rounds, deadline=deadline, control=control, stage="LP bound",
                         price_every=params.price_every, reserve=lambda: t_price[0], escalate=escalate)
    if unwatch is not None:
        unwatch()
    return _outcome(problem, loop.bound, loop.rounds, loop.cuts, loop.priced, t0, loop.complete, "links", loop.message)


def _arc_bound(problem: Problem, deadline: float | None, params: BoundParams,
               control: SolveControl | None) -> LPBound:
    t0 = time.perf_counter()
    simple = simple_bound(problem)
    # the arc count before building: carries + empties + start and end arcs, roughly n * m * 2
    est = 2 * problem.n_items * problem.n_placeholders
    if est > params.arc_max_arcs:
        return LPBound(simple, 0, 0, 0, time.perf_counter() - t0, False, "simple",
                       f"arc model too large for its LP ({est} arcs > {params.arc_max_arcs}): simple bound")
    model = ArcModel(problem)
    lp = ArcLP(model, SolveParams())
    zeros, ones = np.zeros(model.n_arcs), np.ones(model.n_arcs)

    def price(dual: np.ndarray, add: bool) -> tuple[float, int]:
        return lp.matrix.bound(dual, zeros, ones)[0], 0

    unwatch = control.watch(lp.h, "LP bound", mip=False) if control is not None else None
    loop = cut_and_price(lp.h, lambda: model.separate(lp.x(), max_cuts=params.max_cuts), lp.add_cuts, price,
                         max_rounds=params.max_rounds, deadline=deadline, control=control, stage="LP bound",
                         price_every=1, bound=simple)
    if unwatch is not None:
        unwatch()
    return _outcome(problem, loop.bound, loop.rounds, loop.cuts, 0, t0, loop.complete, "arcs", loop.message)


def _outcome(problem: Problem, bound: float, rounds: int, cuts: int, priced: int, t0: float, complete: bool,
             model: str, message: str) -> LPBound:
    """The bound as found, or the simple bound, labelled so, when no LP answer came in time."""
    if not math.isfinite(bound):
        bound = simple_bound(problem)
        model = "simple"
        message = (message + "; " if message else "") + "no LP answer in time"
    return LPBound(bound, rounds, cuts, priced, time.perf_counter() - t0, complete, model, message)
