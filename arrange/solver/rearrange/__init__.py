"""Solvers of rearrangement problems (items that stand on placeholders; DESIGN.md section 3), behind `solve`.

- `mip`: the event-routing model (`events`) solved by HiGHS (`mip`): assignment, which items move, buffers
  and order together; proven optimal over plans in which each item moves at most twice and each placeholder
  holds at most `buffer_uses` items in passing. `node_limit` caps its searches by work, not by the clock.
- `bruteforce`: A* over all move sequences (no limit on moves), for tiny problems.
- `greedy`: the chess-robot baseline (`greedy`).
- `heuristic`: the greedy plan improved by iterated local search (`improve`), with the root LP bound of the model.

`pulp` and `shaking` refuse these problems (SolverError naming the fields).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from arrange.problem import Problem
from arrange.solver.types import Solution, SolveParams, SolverError, Status, Tour

SMALL = 10  # problems up to this many items get two passes per placeholder by default, larger ones one

if TYPE_CHECKING:
    from arrange.solver.rearrange.layout import Layout

Finish = Callable[..., Solution]


@dataclass(frozen=True)
class _Answer:
    tour: Tour | None
    status: Status
    bound: float
    message: str = ""
    stats: dict[str, float] | None = None


def buffer_uses(problem: Problem, params: SolveParams) -> int:
    """How many items each placeholder may hold in passing in the mip model."""
    if params.buffer_uses is not None:
        return params.buffer_uses
    return 2 if problem.n_items <= SMALL else 1


def fields_used(problem: Problem) -> str:
    """The rearrangement fields a problem uses, for messages."""
    used = []
    if any(it.at is not None for it in problem.items):
        used.append("items[].at")
    if any(ph.type == "*" for ph in problem.placeholders):
        used.append("placeholder type '*'")
    if any(ph.fill for ph in problem.placeholders):
        used.append("placeholders[].fill")
    if any(ph.keep_empty for ph in problem.placeholders):
        used.append("placeholders[].keep_empty")
    return ", ".join(used)


def solve_rearrangement(problem: Problem, params: SolveParams, t0: float, finish: Finish) -> Solution:
    """Dispatch a rearrangement problem to `params.method`; `finish` recomputes the cost with the checker."""
    from arrange.solver.rearrange.layout import Layout

    method = params.method
    if method in ("pulp", "shaking"):
        raise SolverError(f"method {method!r} cannot solve rearrangement problems (this one uses "
                          f"{fields_used(problem)}); use mip, heuristic, greedy or bruteforce")
    layout = Layout(problem)
    reason = layout.infeasible_reason()
    if reason is not None:
        return finish(problem, None, "infeasible", math.inf, t0, method, reason)
    deadline = None if params.time_limit is None else t0 + params.time_limit
    if method == "greedy":
        ans = _greedy(layout)
    elif method == "bruteforce":
        ans = _bruteforce(problem)
    elif method == "heuristic":
        ans = _heuristic(layout, params, deadline)
    elif method == "mip":
        ans = _mip(layout, params, deadline)
    else:  # pragma: no cover - SolveParams checks the method
        raise SolverError(f"method {method!r} is not available")
    return finish(problem, ans.tour, ans.status, ans.bound, t0, method, ans.message, ans.stats)


def _greedy(layout: Layout) -> _Answer:
    from arrange.solver.rearrange.greedy import greedy_plan

    tour = greedy_plan(layout)
    if tour is None:
        return _Answer(None, "error", -math.inf, "greedy: a cycle of moves found no free spot to pass through")
    return _Answer(tour, "feasible", -math.inf, "heuristic: no bound")


def _bruteforce(problem: Problem) -> _Answer:
    from arrange.solver.rearrange.bruteforce import bruteforce_rearrangement

    res = bruteforce_rearrangement(problem)
    stats = {"expanded": float(res.expanded)}
    if res.tour is None:
        return _Answer(None, "infeasible", math.inf, "no move sequence reaches a final state", stats)
    return _Answer(res.tour, "optimal", res.cost, "", stats)


def start_plan(layout: Layout, deadline: float | None, seed: int = 0) -> Tour | None:
    """The greedy plan improved by iterated local search from `seed` (None when the greedy finds none)."""
    from arrange.solver.rearrange.greedy import greedy_plan
    from arrange.solver.rearrange.improve import improve

    tour = greedy_plan(layout)
    if tour is None:
        return None
    return improve(layout, tour, deadline, seed=seed)


def _heuristic(layout: Layout, params: SolveParams, deadline: float | None) -> _Answer:
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.mip import root_bound

    budget = None if deadline is None else time.perf_counter() + 0.5 * (deadline - time.perf_counter())
    tour = start_plan(layout, budget, params.seed)
    model = EventModel(layout, buffer_uses(layout.problem, params))
    bound, stats = root_bound(model, params, deadline)
    bound = max(bound, layout.simple_bound())
    if tour is None:
        # the greedy's assignment left a cycle without a buffer: ask the model for any plan in the time left
        from arrange.solver.rearrange.mip import solve_events

        res = solve_events(model, params, None, deadline)
        if res.tour is None:
            status: Status = "infeasible" if res.infeasible else "error"
            return _Answer(None, status, res.bound, "heuristic: no plan found", stats)
        tour = res.tour
        bound = max(bound, res.bound)
    return _Answer(tour, "feasible", bound, "local search from the greedy plan; bound: root LP of the mip model",
                   stats)


DIRECT_SHARE = 0.4  # of the time left: the first phase, on plans that pass nothing through a buffer
START_SHARE = 0.3  # of the time left: the local-search start (with a node limit: START_SHARE_WORK)
START_SHARE_WORK = 0.5


def _mip(layout: Layout, params: SolveParams, deadline: float | None) -> _Answer:
    """Two phases: the model without buffer copies (every item moves at most once, straight to its end) gives a
    good plan quickly; the full model then starts from it and proves (or bounds) over plans through buffers too.
    The first phase's bound holds for direct plans only and is never reported. With a node limit the local
    search gets half the time instead of a tenth, so that it ends at its local optimum, not at a clock share."""
    from arrange.solver.check import check
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.mip import solve_events

    k = buffer_uses(layout.problem, params)
    share = START_SHARE_WORK if params.node_limit is not None else START_SHARE
    budget = None if deadline is None else time.perf_counter() + share * (deadline - time.perf_counter())
    start = start_plan(layout, budget, params.seed) if params.warm_start else None
    stats: dict[str, float] = {"buffer_uses": float(k)}
    if k > 0:
        now = time.perf_counter()
        first = now + DIRECT_SHARE * (deadline - now) if deadline is not None else None
        direct = solve_events(EventModel(layout, 0), params, start, first, max_nodes=params.node_limit)
        stats["direct_seconds"] = time.perf_counter() - now
        stats["direct_proven"] = float(direct.proven)
        if direct.tour is not None and (start is None or direct.cost < check(layout.problem, start).cost - 1e-9):
            start = direct.tour
    model = EventModel(layout, k)
    res = solve_events(model, params, start, deadline, max_nodes=params.node_limit)
    stats.update(res.stats)
    scope = f"each item moves at most twice, each placeholder holds at most {k} item(s) in passing"
    if res.infeasible:
        return _Answer(None, "infeasible", math.inf, f"no plan in which {scope}", stats)
    if res.tour is None:
        return _Answer(None, "error", res.bound, res.message or "no plan found", stats)
    if res.proven:
        return _Answer(res.tour, "optimal", res.bound, f"optimal over plans in which {scope}", stats)
    return _Answer(res.tour, "feasible", max(res.bound, layout.simple_bound()), res.message, stats)
