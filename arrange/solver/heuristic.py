"""Iterated local search for every variant: a short tour fast, for large problems and as the MIP's start.

Start from the greedy tour (or a given one) with its placeholders re-chosen by a
linear assignment for its item order, then descend on the alternating sequence
(`localsearch`): node 2-opt, Or-opt of short even segments (both orientations),
reversal of runs of whole pairs (by default only where types or sections block 2-opt),
and placeholder swaps (a spare for a used one, or two items of a type trading places).
Then repeat a bounded number of rounds:
kick (a double bridge of two adjacent runs of pairs inside one section block,
or, where types, spares or sections leave the assignment open, a random
placeholder re-choice), descend, keep the round if the tour is not longer.
Finally the best tour is re-assigned and polished once more. Rounds are counted,
so a seed fixes the result; `time_limit` is an optional wall-time cap on top.

`heuristic_with_bound` (what `solve(..., method="heuristic")` runs) adds a lower bound: the LP relaxation
with subtour cuts (`bound.lp_bound`), so the answer carries a gap. Tour and bound share one time budget.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from arrange.problem import Problem
from arrange.solver.check import check
from arrange.solver.control import SolveControl, stopped
from arrange.solver.greedy import greedy_tour
from arrange.solver.localsearch import Engine, greedy_single, seq_cost
from arrange.solver.params import HEURISTIC_TIME_LIMIT, BoundParams, HeuristicParams
from arrange.solver.stats import HeuristicStats, SearchStats
from arrange.solver.types import Move, SolverError, Tour

TOUR_SHARE = 0.6  # the share of the time budget the local search may use; the bound gets the rest


def _best_length(eng: Engine) -> float:
    """The length of the best tour found, recomputed (the search's running total can drift from it)."""
    return float(seq_cost(eng.X, eng.best))


def _polish(eng: Engine, params: HeuristicParams, reassign: bool, control: SolveControl | None = None) -> None:
    """Alternate descent and placeholder re-assignment until neither improves (at most 10 rounds, fewer after
    a stop request)."""
    eng.descend(params.or_len)
    for _ in range(10):
        if control is not None:
            control.update("local search, descent and re-assignment", incumbent=_best_length(eng))
        if not reassign or stopped(control) or not eng.reassign():
            break
        eng.descend(params.or_len)


def start_tour(problem: Problem) -> Tour:
    """The greedy tour (`greedy_tour`'s rule); for one type and one section as one compiled loop over the
    precomputed distances (the same rule and ties, a small fraction of greedy's time)."""
    if not (problem.is_single_type and len(problem.sections) == 1):
        return greedy_tour(problem)
    n = problem.n_items
    items = np.zeros(n, dtype=np.int64)
    places = np.zeros(n, dtype=np.int64)
    greedy_single(np.ascontiguousarray(problem.d_start_item, dtype=float),
                  np.ascontiguousarray(problem.d_item_place, dtype=float), items, places)
    return tuple(Move(i, p) for i, p in zip(items.tolist(), places.tolist(), strict=True))


def heuristic_tour(
    problem: Problem,
    seed: int = 0,
    time_limit: float | None = None,
    params: HeuristicParams | None = None,
    initial: Tour | None = None,
    control: SolveControl | None = None,
) -> Tour:
    """A short feasible tour by iterated local search; the same seed gives the same tour
    unless `time_limit` (seconds, the only wall-clock condition) or a stop requested through `control`
    cuts the rounds short."""
    return _run(problem, seed, time_limit, params or HeuristicParams(), initial, control)[0]


def _run(
    problem: Problem, seed: int, time_limit: float | None, params: HeuristicParams, initial: Tour | None,
    control: SolveControl | None = None,
) -> tuple[Tour, SearchStats]:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed: expected a non-negative integer, got {seed!r}")
    if time_limit is not None and not (time_limit > 0 and math.isfinite(time_limit)):
        raise ValueError(f"time_limit: expected a positive number of seconds, got {time_limit!r}")
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + time_limit
    start = start_tour(problem) if initial is None else initial
    if initial is not None:  # a made start is checked once, with the result, at the end
        res = check(problem, start)
        if not res.feasible:
            raise SolverError(f"heuristic: the initial tour is infeasible: {'; '.join(res.errors)}")
    single = problem.is_single_type and len(problem.sections) == 1
    eng = Engine(problem, params.neighbours, int(seed), pair_reverse=params.pair_reverse or not single)
    eng.set_tour(start)
    reassign = problem.n_items <= params.max_reassign_n
    t_polish = time.perf_counter()
    if reassign:
        eng.reassign()
    eng.push_all()
    _polish(eng, params, reassign, control)
    t_polish = time.perf_counter() - t_polish
    # under a time cap, stop the rounds early enough for the final polish (it costs about the first one)
    stop = None if deadline is None else deadline - min(0.3 * (deadline - t0), 1.5 * t_polish)
    rounds = params.round_count(problem.n_items)
    accept = params.accept_ppm * min(1.0, params.accept_ref_n / max(1, problem.n_items))
    chunk = max(1, params.chunk)
    done = 0
    while done < rounds:
        if stop is not None and time.perf_counter() > stop:
            break
        if control is not None:
            if control.stop_requested:
                break
            control.update(f"local search, round {done}", incumbent=_best_length(eng))
        step = min(chunk, rounds - done)
        got = eng.ils(step, params.max_bridge, params.or_len, params.place_kicks, accept,
                       params.patience, params.max_strength)
        done += got
        if got < step:
            break  # nothing to perturb (one pair per block, placeholders fixed)
        if params.reassign_every and reassign and done % params.reassign_every == 0:
            _polish(eng, params, True)
    eng.go_best()
    if reassign and (deadline is None or time.perf_counter() < deadline) and not stopped(control):
        _polish(eng, params, True, control)
        eng.go_best()
    tour = eng.tour()
    res = check(problem, tour)
    if not res.feasible:  # never expected; refuse rather than return a broken tour
        raise SolverError(f"heuristic: produced an infeasible tour: {'; '.join(res.errors)}")
    return tour, SearchStats(done, time.perf_counter() - t0, res.cost, **eng.counts())


@dataclass(frozen=True)
class HeuristicResult:
    """A heuristic tour with a lower bound: `proven` when the bound meets the cost (1e-9 relative)."""

    tour: Tour
    cost: float
    bound: float
    proven: bool
    message: str
    stats: HeuristicStats


def heuristic_with_bound(
    problem: Problem,
    seed: int = 0,
    time_limit: float | None = None,
    params: HeuristicParams | None = None,
    bound_params: BoundParams | None = None,
    control: SolveControl | None = None,
) -> HeuristicResult:
    """The local search's tour and the LP bound with subtour cuts, within `time_limit` seconds together
    (None: `HEURISTIC_TIME_LIMIT`). The search may use `TOUR_SHARE` of the budget (it stops earlier when
    its rounds are done, at small sizes long before), the bound the rest; a bound stopped by the time
    limit is the Lagrangian bound of its last priced duals, still valid, only weaker; so is one stopped by a
    request through `control`."""
    if time_limit is not None and not (time_limit > 0 and math.isfinite(time_limit)):
        raise ValueError(f"time_limit: expected a positive number of seconds, got {time_limit!r}")
    t0 = time.perf_counter()
    budget = HEURISTIC_TIME_LIMIT if time_limit is None else time_limit
    tour, info = _run(problem, seed, TOUR_SHARE * budget, params or HeuristicParams(), None, control)
    from arrange.solver.bound import lp_bound  # HiGHS: only for the bound

    lb = lp_bound(problem, tour, deadline=t0 + budget, params=bound_params, control=control)
    cost = info.cost
    bound = min(lb.bound, cost)
    proven = lb.bound >= cost - 1e-9 * max(1.0, abs(cost))
    what = {"links": "LP bound of the link model with subtour cuts",
            "arcs": "LP bound of the arc model with subtour cuts (root, no branching)",
            "simple": "simple bound (entries and carries at their cheapest; no LP in time)"}[lb.model]
    if lb.model == "simple":
        message = f"heuristic tour; {what}" + (f" ({lb.message})" if lb.message else "")
    else:
        state = "solved to the end" if lb.complete else (
            "stopped early, Lagrangian bound of the last priced duals" if lb.model == "links"
            else "stopped early, LP value of the last round")
        message = f"heuristic tour; {what}, {state}" + (f" ({lb.message})" if lb.message else "")
    return HeuristicResult(tour, cost, bound, proven, message, HeuristicStats(info, lb))
