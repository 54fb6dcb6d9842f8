"""Solvers of the joint assignment-routing problem, all behind `solve(problem, params) -> Solution`.

The public names: `solve`, `SolveParams` and each method's own parameters nested in it (`HeuristicParams`,
`BoundParams`, `LinkParams`, `ArcParams`, `BranchParams`, `ShakingParams`, `PulpParams`), `Solution` with its typed
statistics (`SearchStats`, `HeuristicStats`, `LPBound`, `LinkStats`, `ArcStats`, `BranchStats`, `ShakingStats`,
`RearrangeStats`), the checker (`check`, `tour_cost`), `SolveControl` and `Progress`, and the building blocks a
study may time on their own: `heuristic_tour` (the local search alone), `lp_bound` (the LP bound of a tour)
and `kernels_compiled`.
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from arrange.solver.check import TourCheck, check, tour_cost
from arrange.solver.compiled import kernels_compiled
from arrange.solver.control import STOPPED, Progress, SolveControl, stopped
from arrange.solver.params import (
    HEURISTIC_TIME_LIMIT,
    ArcParams,
    BoundParams,
    BranchParams,
    HeuristicParams,
    LinkParams,
    PulpParams,
    ShakingParams,
)
from arrange.solver.stats import (
    ArcStats,
    BranchStats,
    HeuristicStats,
    LinkStats,
    LPBound,
    RearrangeStats,
    SearchStats,
    ShakingStats,
    SolveStats,
)
from arrange.solver.types import METHODS, ExactResult, Move, Solution, SolveParams, SolverError, Status, Tour, as_tour

if TYPE_CHECKING:  # the package itself loads without numpy, so the command line's --help stays quick
    from arrange.problem import Problem
    from arrange.solver.bound import lp_bound
    from arrange.solver.heuristic import heuristic_tour

__all__ = [
    "ArcParams", "ArcStats", "BoundParams", "BranchParams", "BranchStats", "HEURISTIC_TIME_LIMIT", "HeuristicParams",
    "HeuristicStats", "LPBound", "LinkParams", "LinkStats", "METHODS", "Move", "Progress", "PulpParams",
    "RearrangeStats", "SearchStats", "ShakingParams", "ShakingStats", "Solution", "SolveControl", "SolveParams",
    "SolveStats", "SolverError", "Status", "Tour", "TourCheck", "as_tour", "check", "heuristic_tour",
    "kernels_compiled", "lp_bound", "solve", "tour_cost",
]

_LAZY = {"heuristic_tour": "arrange.solver.heuristic", "lp_bound": "arrange.solver.bound"}


def __getattr__(name: str) -> Any:
    """The building blocks that need numpy, loaded when first asked for."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _finish(problem: Problem, tour: Tour | None, status: Status, bound: float, t0: float, method: str,
            message: str = "", stats: SolveStats | Mapping[str, float] | None = None) -> Solution:
    """A `Solution` whose cost comes from the independent checker (named counts become `RearrangeStats`)."""
    if isinstance(stats, Mapping):
        stats = RearrangeStats(dict(stats))
    seconds = time.perf_counter() - t0
    if tour is None:
        return Solution(status, (), math.inf, bound, seconds, method, message, stats)
    verdict = check(problem, tour)
    if not verdict.feasible:
        return Solution("error", tour, math.inf, bound, seconds, method,
                        "solver returned an infeasible tour: " + "; ".join(verdict.errors), stats)
    if status == "optimal":
        bound = verdict.cost
    return Solution(status, tour, verdict.cost, bound, seconds, method, message, stats)


def _stopped(problem: Problem, tour: Tour | None, status: Status, bound: float, message: str,
             control: SolveControl | None) -> tuple[Status, float, str]:
    """After a stop request: the answer is `feasible` unless already proven, with a finite bound (the simple
    one when no LP answer was reached) and a message that says why it ended."""
    if not stopped(control) or status == "optimal" or tour is None:
        return status, bound, message
    if not math.isfinite(bound):
        from arrange.solver.model import simple_bound

        bound = simple_bound(problem)
    return "feasible", bound, STOPPED


def _exact(problem: Problem, params: SolveParams, t0: float, control: SolveControl | None) -> Solution:
    """Methods mip and pulp: a short local search gives the upper bound and the start, then the exact model."""
    from arrange.solver.heuristic import heuristic_tour as search
    from arrange.solver.linklp import applies

    method = params.method
    deadline = None if params.time_limit is None else t0 + params.time_limit
    budget = None if params.time_limit is None else 0.2 * params.time_limit
    links = method == "mip" and applies(problem)
    hp = params.heuristic
    if links and hp.rounds is None:
        # one type, one section, n = m: the symmetric link model; a short search gives the upper bound for
        # reduced-cost fixing and the first incumbent of the branch and cut
        n = problem.n_items
        hp = replace(hp, rounds=int(min(1000, max(60, n * n / 32))))
    # the warm start is kept at every size: without it the arc model solved the chess, packing and tiny sets
    # 10-25 % faster (CPU) but conveyor 37 % slower and random typed problems of 16-32 items 1.4-2.4 times
    # slower (up to 4 times on single instances); only at 8 items or fewer was it as fast, by 2-3 ms
    start = search(problem, seed=params.seed, time_limit=budget, params=hp, control=control) \
        if params.warm_start else None
    if start is not None and stopped(control):
        st, bound, msg = _stopped(problem, start, "feasible", -math.inf, "", control)
        return _finish(problem, start, st, bound, t0, method, msg)
    res: ExactResult
    if links:
        from arrange.solver.links import solve_links

        res = solve_links(problem, params, start, deadline, control)
    elif method == "mip":
        from arrange.solver.mip import solve_arc_model

        res = solve_arc_model(problem, params, start, deadline, control)
    else:
        from arrange.solver.pulp_backend import solve_arc_model as solve_with_pulp

        res = solve_with_pulp(problem, params, start, deadline)
    if res.tour is None:
        status: Status = "infeasible" if "infeasible" in res.message else "error"
        return _finish(problem, None, status, res.bound, t0, method, res.message, res.stats)
    st, bound, msg = _stopped(problem, res.tour, "optimal" if res.proven else "feasible", res.bound, res.message,
                              control)
    return _finish(problem, res.tour, st, bound, t0, method, msg, res.stats)


def solve(problem: Problem, params: SolveParams | None = None, control: SolveControl | None = None) -> Solution:
    """Solve with `params.method`: mip | pulp | shaking | greedy | bruteforce | heuristic.

    `control` (optional) receives progress reports and carries stop requests: the mip and heuristic methods
    then end their search and answer with the best tour found, status `feasible`, with a valid bound."""
    params = params or SolveParams()
    t0 = time.perf_counter()
    if control is not None:
        control.start()
    method = params.method
    if problem.is_rearrangement:
        from arrange.solver.rearrange import solve_rearrangement

        return solve_rearrangement(problem, params, t0, _finish, control)
    if problem.pick_cost > 0:
        # pick_cost alone changes no rule: solve without it, every item moves once, the cost grows by n * pick_cost
        sol = solve(replace(problem, pick_cost=0.0), params, control)
        shift = problem.pick_cost * problem.n_items
        return _finish(problem, sol.tour or None, sol.status, sol.bound + shift, t0, sol.method, sol.message,
                       sol.stats)
    if method == "greedy":
        from arrange.solver.greedy import greedy_tour

        return _finish(problem, greedy_tour(problem), "feasible", -math.inf, t0, method, "heuristic: no bound")
    if method == "bruteforce":
        from arrange.solver.bruteforce import bruteforce_tour

        tour, _ = bruteforce_tour(problem)
        return _finish(problem, tour, "optimal", -math.inf, t0, method)
    if method == "shaking":
        from arrange.solver.shaking import shaking_tour

        tour, _, stats = shaking_tour(problem, params.shaking.max_orders, params.shaking.prune)
        return _finish(problem, tour, "optimal", -math.inf, t0, method, stats=stats)
    if method == "heuristic":
        from arrange.solver.heuristic import heuristic_with_bound

        # local search, then the LP bound with subtour cuts, both within the time limit (default 50 s)
        hres = heuristic_with_bound(problem, seed=params.seed, time_limit=params.time_limit, params=params.heuristic,
                                    bound_params=params.bound, control=control)
        st, bound, msg = _stopped(problem, hres.tour, "optimal" if hres.proven else "feasible", hres.bound,
                                  hres.message, control)
        return _finish(problem, hres.tour, st, bound, t0, method, msg, hres.stats)
    if method in ("mip", "pulp"):
        if params.node_limit is not None:
            limit = min(params.branch.max_nodes, params.node_limit)
            params = replace(params, branch=replace(params.branch, max_nodes=limit))
        return _exact(problem, params, t0, control)
    raise SolverError(f"method {method!r} is not available")
