"""Exact solve of the one-type, one-section, n = m problem on the symmetric link model (`linklp`), with HiGHS.

The solve: an LP over the k nearest candidate links and the heuristic tour's links; the cut-and-price loop
(`cutloop`): subtour cuts on fractional answers (support components, then exact min cuts after shrinking links
at 1) and pricing of all n*n links with the LP duals, whose Lagrangian bound is valid at every round; a local
search on the links of smallest reduced cost for a better upper bound; fixing to zero every link whose reduced
cost plus the bound exceeds the upper bound; then the branch and cut of `branch` on the surviving links
(rebuilt on fewer links once many are ruled out).
"""

from __future__ import annotations

import math
import time

import numpy as np

from arrange.problem import Problem
from arrange.solver.branch import branch_and_cut
from arrange.solver.check import check
from arrange.solver.control import STOPPED, SolveControl, stopped
from arrange.solver.cutloop import cut_and_price
from arrange.solver.greedy import greedy_tour
from arrange.solver.highs import MS
from arrange.solver.linklp import LinkGraph, LinkLP, Pricing, applies
from arrange.solver.params import SolveParams
from arrange.solver.stats import BranchStats, LinkStats
from arrange.solver.types import ExactResult, Tour
from arrange.solver.unique import sorted_unique

EPS_REL = 1e-10  # a bound within this share of the incumbent proves it
WIDE_FROM = 150  # from about 150 pairs on, the trees are larger and wider strong branching repays its LPs

__all__ = ["LinkGraph", "applies", "lp_guided_tour", "solve_links"]


def lp_guided_tour(problem: Problem, g: LinkGraph, tour: Tour, rc: np.ndarray, rounds: int, seed: int,
                   width: int = 5, deadline: float | None = None, control: SolveControl | None = None) -> Tour:
    """Iterated local search from `tour` whose candidate links are, per node, the `width` links of smallest
    LP reduced cost plus the `width` nearest: the LP points at the links an optimal tour is likely to use.
    Rounds run in chunks of 256; `deadline` (a `time.perf_counter()` value) or a stop requested through
    `control` ends them between chunks."""
    from arrange.solver.localsearch import Engine

    n = g.n
    eng = Engine(problem, width, seed)
    rc_ip = rc[: n * n].reshape(n, n)
    w = min(width, n)
    cand = np.full((g.n_nodes, 2 * w), -1, dtype=np.int64)
    cand[:n, :w] = n + np.argpartition(rc_ip, w - 1, axis=1)[:, :w]
    cand[n:2 * n, :w] = np.argpartition(rc_ip, w - 1, axis=0)[:w, :].T
    cand[:n, w:] = eng.nb[:n, :w]
    cand[n:2 * n, w:] = eng.nb[n:2 * n, :w]
    cand[g.s, :w] = np.argpartition(rc[n * n : n * n + n], w - 1)[:w]
    cand[g.e, :w] = n + np.argpartition(rc[n * n + n :], w - 1)[:w]
    cand[g.s, w:] = eng.nb[g.s, :w]
    cand[g.e, w:] = eng.nb[g.e, :w]
    eng.use_candidates(cand)
    eng.set_tour(tour)
    eng.push_all()
    eng.descend(2)
    done = 0
    while done < rounds and (deadline is None or time.perf_counter() < deadline) and not stopped(control):
        step = min(256, rounds - done)
        eng.ils(step, 30, 2, 0, 0.0, 100, 1)
        done += step
    eng.go_best()
    return eng.tour()


def solve_links(problem: Problem, params: SolveParams, incumbent: Tour | None, deadline: float | None,
                control: SolveControl | None = None) -> ExactResult:
    """Solve to proven optimality (or until `deadline`, a `time.perf_counter()` value, or a stop requested
    through `control`)."""
    lk = params.links
    t_start = time.perf_counter()
    g = LinkGraph(problem)
    best_tour = incumbent
    best_cost = check(problem, incumbent).cost if incumbent is not None else math.inf

    def offer(tour: Tour | None) -> None:
        nonlocal best_tour, best_cost
        if tour is None:
            return
        cost = check(problem, tour).cost
        if cost < best_cost - 1e-12:
            best_tour, best_cost = tour, cost

    def stats(guided_ub: float = math.inf, kept_links: int = 0, branch: BranchStats | None = None) -> LinkStats:
        return LinkStats(g.n_links, loop.cuts, loop.rounds, loop.priced, loop.bound, ub, lp_seconds, guided_ub,
                         kept_links, branch)

    # a tour's links keep the first LP feasible: the incumbent's, or else the greedy tour's
    start = incumbent if incumbent is not None else greedy_tour(problem)
    lp = LinkLP(g, params, sorted_unique(np.concatenate([g.candidates(lk.k), g.tour_links(start)])))
    last: list[Pricing] = []

    def price(dual: np.ndarray, add: bool) -> tuple[float, int]:
        pricing = lp.price(dual, full=True)
        if not add:
            return pricing.value, 0
        last[:] = [pricing]
        return pricing.value, lp.add_priced(pricing, lk.max_add)

    # --- LP: cut and price until neither adds anything ---------------------
    unwatch = control.watch(lp.h, "LP", mip=False) if control is not None else None
    loop = cut_and_price(lp.h, lambda: g.separate(lp.cols, lp.x()), lp.add_cuts, price,
                         max_rounds=lk.max_lp_rounds, deadline=deadline, control=control, stage="LP",
                         incumbent=best_cost)
    if unwatch is not None:
        unwatch()
    bound = loop.bound
    if loop.complete:
        x = lp.x()
        offer(g.links_to_tour(lp.cols[x > 0.5]) if np.all(np.abs(x - np.rint(x)) < 1e-9) else None)
    ub = best_cost
    lp_seconds = time.perf_counter() - t_start
    if best_tour is None:
        offer(start)
    assert best_tour is not None
    if not loop.complete and stopped(control):
        return ExactResult(best_tour, best_cost, min(bound, best_cost), False, STOPPED, stats())
    if bound >= best_cost - EPS_REL * max(1.0, best_cost):
        return ExactResult(best_tour, best_cost, best_cost, True, "", stats())
    if bound >= best_cost * (1.0 - params.rel_gap):
        return ExactResult(best_tour, best_cost, bound, False, "stopped at the requested relative gap", stats())
    if loop.complete:
        rc, fix_value = last[0].rc, last[0].value
    else:
        if deadline is None or time.perf_counter() < deadline:
            lp.h.run()  # the duals must belong to the rows as they are now
        if lp.h.getModelStatus() != MS.kOptimal:
            return ExactResult(best_tour, best_cost, min(bound, best_cost), False, "time limit reached", stats())
        pricing = lp.price(lp.duals(), full=True)
        rc, fix_value = pricing.rc, pricing.value
        bound = max(bound, fix_value)
    # reduced-cost fixing needs the bound and the reduced costs of one and the same dual answer
    rounds = min(lk.guided_rounds, int(lk.guided_scale * g.n * g.n))
    if rounds >= 100 and best_cost - fix_value > 1e-9 * max(1.0, best_cost):  # below 100 rounds (about 58 pairs)
        # the search does not repay its set-up
        offer(lp_guided_tour(problem, g, best_tour, rc, rounds, params.seed, deadline=deadline, control=control))
    guided_ub = best_cost

    # --- reduced-cost fixing against the incumbent, then a fresh model on the surviving links -------
    keep = np.flatnonzero(fix_value + np.maximum(rc, 0.0) <= best_cost + 1e-9)
    lp = lp.rebuilt(keep)
    bp = params.branch
    strong = bp.strong_candidates if bp.strong_candidates is not None else (8 if g.n >= WIDE_FROM else 4)
    res = branch_and_cut(lp, g.n_links, problem, best_tour, best_cost, fix_value, rc, float(params.rel_gap),
                         deadline, bp, strong, control)
    return ExactResult(res.tour, res.cost, res.bound, res.proven, res.message,
                       stats(guided_ub=guided_ub, kept_links=len(keep), branch=res.stats))
