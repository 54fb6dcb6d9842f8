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

import numpy as np

from arrange.problem import Problem
from arrange.solver.control import STOPPED, SolveControl, stopped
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


REARRANGEMENT_METHODS = ("mip", "heuristic", "greedy", "bruteforce")  # the methods that honour occupancy
AWAY_FROM_BUFFERS = 3  # at most this many assignments priced away from the buffer passes of the plan before


def solve_rearrangement(problem: Problem, params: SolveParams, t0: float, finish: Finish,
                        control: SolveControl | None = None) -> Solution:
    """Dispatch a rearrangement problem to `params.method`; `finish` recomputes the cost with the checker.
    `control`: progress reports, and a stop request that ends mip and heuristic like their time limit (the
    answer then says so: `feasible`, "stopped on request")."""
    from arrange.solver.rearrange.layout import Layout

    method = params.method
    if method not in REARRANGEMENT_METHODS:
        raise SolverError(f"method {method!r} cannot solve rearrangement problems (this one uses "
                          f"{fields_used(problem)}); use {', '.join(REARRANGEMENT_METHODS[:-1])} or "
                          f"{REARRANGEMENT_METHODS[-1]}")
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
        ans = _heuristic(layout, params, deadline, control)
    elif method == "mip":
        ans = _mip(layout, params, deadline, control)
    else:  # pragma: no cover - SolveParams checks the method
        raise SolverError(f"method {method!r} is not available")
    if stopped(control) and ans.status == "feasible":
        ans = _Answer(ans.tour, ans.status, ans.bound, STOPPED, ans.stats)
    ans = _proven_by_simple_bound(problem, layout, ans)
    return finish(problem, ans.tour, ans.status, ans.bound, t0, method, ans.message, ans.stats)


def _proven_by_simple_bound(problem: Problem, layout: Layout, ans: _Answer) -> _Answer:
    """A plan that costs no more than the bound every plan meets (`Layout.simple_bound`; e.g. no move at all,
    when every item may stay) is optimal whichever method found it, over all plans."""
    from arrange.solver.check import check

    if ans.tour is None or ans.status not in ("feasible", "optimal") or (ans.status == "optimal" and not ans.message):
        return ans  # an unqualified proof says all there is to say
    floor = layout.simple_bound()
    cost = check(problem, ans.tour).cost
    if cost > floor + 1e-9 * max(1.0, abs(floor)):
        return ans
    return _Answer(ans.tour, "optimal", floor, "proven: the plan meets the bound every plan meets", ans.stats)


def _greedy(layout: Layout) -> _Answer:
    from arrange.solver.rearrange.greedy import greedy_plan, why_no_plan

    tour = greedy_plan(layout)
    if tour is None:
        return _Answer(None, "error", -math.inf, f"greedy: {why_no_plan(layout)}")
    return _Answer(tour, "feasible", -math.inf, "heuristic: no bound")


def _bruteforce(problem: Problem) -> _Answer:
    from arrange.solver.rearrange.bruteforce import bruteforce_rearrangement

    res = bruteforce_rearrangement(problem)
    stats = {"expanded": float(res.expanded)}
    if res.tour is None:
        return _Answer(None, "infeasible", math.inf, "no move sequence reaches a final state", stats)
    return _Answer(res.tour, "optimal", res.cost, "", stats)


def passes(layout: Layout, tour: Tour) -> np.ndarray:
    """How many items each placeholder holds in passing in `tour`: moves onto it by items that move again."""
    last = {mv.item: k for k, mv in enumerate(tour)}
    out = np.zeros(layout.m, dtype=np.int64)
    for k, mv in enumerate(tour):
        if last[mv.item] > k:
            out[mv.placeholder] += 1
    return out


def start_plan(layout: Layout, deadline: float | None, seed: int = 0,
               control: SolveControl | None = None) -> Tour | None:
    """The best plan the local search reaches from `seed` (None when neither start has a plan); a stop request
    through `control` ends the search like the deadline."""
    return start_plan_from(layout, deadline, seed, control)[0]


def start_plan_from(layout: Layout, deadline: float | None, seed: int = 0,
                    control: SolveControl | None = None) -> tuple[Tour | None, str]:
    """`start_plan` and where its search began: the greedy plan, and the least-moves plan where its
    destinations differ (each improved by iterated local search, the first with half the time; the cheaper
    kept, the greedy's on a tie). A fill spot given to an item that could stay costs a move more, which the
    local search, keeping the set of items that move, cannot take back. When the plan kept passes items through
    buffers, up to AWAY_FROM_BUFFERS more least-moves plans, each pricing the destinations that made items wait
    pick_cost higher (the pass's extra move), are improved the same way."""
    from arrange.solver.check import check
    from arrange.solver.rearrange.greedy import greedy_plan, least_moves_plan
    from arrange.solver.rearrange.improve import improve

    starts = [(t, how) for t, how in ((greedy_plan(layout), "the greedy plan"),
                                      (least_moves_plan(layout), "the least-moves plan")) if t is not None]
    if len(starts) == 2 and starts[0][0] == starts[1][0]:
        starts = starts[:1]  # the same destinations give the same plan, and the same search
    best: tuple[Tour | None, str] = (None, "")
    best_cost = math.inf
    for k, (tour, how) in enumerate(starts):
        last = k == len(starts) - 1
        tour = improve(layout, tour, deadline if last else _share(deadline, 0.5), seed=seed, control=control)
        cost = check(layout.problem, tour).cost
        if cost < best_cost - 1e-9 * max(1.0, abs(cost)):
            best, best_cost = (tour, how), cost
    # a plan that passes items through buffers: price the destinations that made them wait higher, assign again
    penalty = np.zeros((layout.n, layout.m))
    latest = best[0]
    for _ in range(AWAY_FROM_BUFFERS):
        ends = {mv.item: mv.placeholder for mv in latest or ()}  # the last move of each item
        moved = [mv.item for mv in latest or ()]
        twice = {i for i in moved if moved.count(i) > 1}
        if not twice or stopped(control) or (deadline is not None and time.perf_counter() > deadline):
            break
        for i in twice:
            penalty[i, ends[i]] += layout.problem.pick_cost
        latest = least_moves_plan(layout, penalty)
        if latest is None:
            break
        latest = improve(layout, latest, deadline, seed=seed, control=control)
        cost = check(layout.problem, latest).cost
        if cost < best_cost - 1e-9 * max(1.0, abs(cost)):
            best, best_cost = (latest, "the least-moves plan assigned away from buffers"), cost
    return best


def _heuristic(layout: Layout, params: SolveParams, deadline: float | None, control: SolveControl | None) -> _Answer:
    from arrange.solver.check import check
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.mip import root_bound

    tour, start = start_plan_from(layout, _share(deadline, 0.5), params.seed, control)
    k = buffer_uses(layout.problem, params)
    model = EventModel(layout, k)
    # the smaller of two LP bounds: the direct plans', and the plans' that pass an item through a buffer
    bound, stats = root_bound(EventModel(layout, 0) if k > 0 else model, params, deadline, control=control,
                              stage="bound of the plans without buffers")
    passing = model.passing_row() if k > 0 else None
    if passing is not None:
        bound = min(bound, root_bound(model, params, deadline, max_rounds=PASS_ROUNDS, extra_rows=[passing],
                                      control=control, stage="bound of the plans through a buffer")[0])
    bound = max(bound, layout.simple_bound())
    if tour is None:
        # the greedy found none: ask the model for any plan in the time left
        from arrange.solver.rearrange.greedy import why_no_plan
        from arrange.solver.rearrange.mip import solve_events

        res = solve_events(model, params, None, deadline, control=control, stage="a first plan")
        if res.tour is None:
            status: Status = "infeasible" if res.infeasible else "error"
            return _Answer(None, status, res.bound, "heuristic: no plan found", stats)
        tour = res.tour
        bound = max(bound, res.bound)
        how = f"the mip model's first plan (the greedy found none: {why_no_plan(layout)})"
    else:
        how = f"local search from {start}"
    if check(layout.problem, tour).cost <= bound + 1e-9 * max(1.0, abs(bound)):
        return _Answer(tour, "optimal", bound, f"{how}; optimal over plans in which {_scope(k)}: it meets the "
                       "model's root LP bound", stats)
    return _Answer(tour, "feasible", bound, f"{how}; bound: root LPs of the mip model (direct plans, plans through "
                   "a buffer)", stats)


def _scope(k: int) -> str:
    """The plans the event model holds, with `k` passing copies a placeholder."""
    return f"each item moves at most twice, each placeholder holds at most {k} item(s) in passing"


DIRECT_SHARE = 0.4  # of the time left: the direct phase, when the passing plans' LP bound leaves them open
PASS_SHARE = 0.3  # of the time left: the LP rounds on the plans that pass an item through a buffer
PASS_ROUNDS = 20  # and at most this many of them (on 32 pieces 60 rounds of the full model take 1-2 minutes)
START_SHARE = 0.3  # of the time left: the local-search start (with a node limit: START_SHARE_WORK)
START_SHARE_WORK = 0.5


def _share(deadline: float | None, share: float) -> float | None:
    if deadline is None:
        return None
    now = time.perf_counter()
    return now + share * (deadline - now)


def _mip(layout: Layout, params: SolveParams, deadline: float | None, control: SolveControl | None) -> _Answer:
    """Every plan passes some item through a buffer spot or none, and the two kinds are bounded apart. First the
    passing plans: the full model with "some copy visited" (LP cut rounds only; a pass costs a move more, so
    their bound often clears the start plan at once). Then the direct plans: the model without buffer copies
    (each item moves at most once, straight to its end), searched by HiGHS with all the time left when the
    passing plans are cleared. The answer's bound is the smaller of the two kinds' bounds; when the passing
    plans stay open, the full model is solved as a whole after the direct phase and its bound counts too.
    With a node limit the local search gets half the time instead of a share, and the LP rounds are not
    cut by the clock, so that a run ended by the limit repeats."""
    from arrange.solver.check import check
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.mip import closes, root_bound, solve_events

    k = buffer_uses(layout.problem, params)
    by_work = params.node_limit is not None
    budget = _share(deadline, START_SHARE_WORK if by_work else START_SHARE)
    start = start_plan(layout, budget, params.seed, control) if params.warm_start else None
    best = math.inf if start is None else check(layout.problem, start).cost
    stats: dict[str, float] = {"buffer_uses": float(k)}
    scope = _scope(k)
    uses: int | np.ndarray = k
    if start is not None and params.buffer_uses is None:
        # the model holds the start plan: a placeholder it passes more items through (a tray's one staging cell
        # breaking every cycle) gets that many copies
        need = passes(layout, start)
        more = np.flatnonzero(need > k)
        if len(more):
            uses = np.maximum(need, k)
            scope += " (" + ", ".join(f"placeholder {q}: {need[q]}" for q in more.tolist()) + ")"
            stats["buffer_uses_max"] = float(need.max())
    full = EventModel(layout, uses)
    passing = full.passing_row() if k > 0 else None
    pass_bound = math.inf  # no plan passes an item through a buffer
    if passing is not None:
        now = time.perf_counter()
        pass_bound, lp = root_bound(full, params, deadline if by_work else _share(deadline, PASS_SHARE),
                                    max_rounds=PASS_ROUNDS, extra_rows=[passing], enough=best, control=control,
                                    stage="plans through a buffer")
        stats["pass_bound"] = pass_bound
        stats["pass_lp_rounds"] = lp["lp_rounds"]
        stats["pass_seconds"] = time.perf_counter() - now
    cleared = closes(best, pass_bound, params.rel_gap) if math.isfinite(best) else math.isinf(pass_bound)
    if k == 0 or cleared:
        res = solve_events(EventModel(layout, 0) if k > 0 else full, params, start, deadline,
                           max_nodes=params.node_limit, cutoff=best, control=control,
                           stage="plans without buffers" if k > 0 else "all plans", cap=pass_bound)
        stats.update(res.stats)
        stats["passing_cleared"] = float(k > 0)
        stats["direct_proven"] = float(res.proven)
        if k > 0 and res.cleared and res.tour is None and start is not None:
            # the start plan passes an item through a buffer, and neither kind of plan beats it
            return _Answer(start, "optimal", min(res.bound, pass_bound, best),
                           f"optimal over plans in which {scope}", stats)
        if res.infeasible:
            if math.isinf(pass_bound) and start is None:
                return _Answer(None, "infeasible", math.inf, f"no plan in which {scope}", stats)
        elif res.tour is not None and closes(res.cost, pass_bound, params.rel_gap):
            bound = min(res.bound, pass_bound)
            if res.proven:
                return _Answer(res.tour, "optimal", bound, f"optimal over plans in which {scope}", stats)
            return _Answer(res.tour, "feasible", max(bound, layout.simple_bound()), res.message, stats)
        elif res.tour is None and not math.isfinite(best):
            return _Answer(None, "error", res.bound, res.message or "no plan found", stats)
        # the direct plans are gone or the best plan known is not one of them: solve the full model
        direct_bound = math.inf if res.infeasible else res.bound
        start = res.tour if res.tour is not None and res.cost < best - 1e-9 else start
    else:
        direct = solve_events(EventModel(layout, 0), params, start, _share(deadline, DIRECT_SHARE),
                              max_nodes=params.node_limit, cutoff=best, control=control,
                              stage="plans without buffers", cap=pass_bound)
        stats["direct_proven"] = float(direct.proven)
        stats["direct_cleared"] = float(direct.cleared)
        direct_bound = math.inf if direct.infeasible else direct.bound
        if direct.tour is not None and direct.cost < best - 1e-9:
            start = direct.tour
    res = solve_events(full, params, start, deadline, max_nodes=params.node_limit, control=control,
                       stage="all plans")
    stats.update(res.stats)
    if (res.infeasible or res.tour is None) and start is not None:
        # only with a `buffer_uses` that the start plan exceeds: the model left it out, but it stands
        return _Answer(start, "feasible", layout.simple_bound(), f"the start plan, which lies outside the model "
                       f"({scope}): no plan of the model found" + (f" ({res.message})" if res.message else ""), stats)
    if res.infeasible:
        return _Answer(None, "infeasible", math.inf, f"no plan in which {scope}", stats)
    if res.tour is None:
        return _Answer(None, "error", res.bound, res.message or "no plan found", stats)
    if res.proven:
        return _Answer(res.tour, "optimal", res.bound, f"optimal over plans in which {scope}", stats)
    bound = min(max(res.bound, min(direct_bound, pass_bound), layout.simple_bound()), res.cost)
    if closes(res.cost, bound, params.rel_gap):
        # every plan is direct or passes an item through a buffer: the two kinds' bounds prove what the last
        # search left open
        stats["proven_by_kinds"] = 1.0
        return _Answer(res.tour, "optimal", bound, f"optimal over plans in which {scope}", stats)
    return _Answer(res.tour, "feasible", bound, res.message, stats)
