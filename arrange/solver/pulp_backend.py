"""The arc model through PuLP, so that CBC (bundled), HiGHS or a commercial solver can be chosen by name.

LP cut rounds, then integer solves with subtour cuts, each restarted after the cuts of its answer. PuLP
reports no bound for most solvers and its HiGHS interface calls a time-limit stop "Optimal", so a
solve counts as proven only when the solver says optimal AND it finished well inside its time limit.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pulp

from arrange.problem import Problem
from arrange.solver.check import check
from arrange.solver.model import ArcModel, simple_bound
from arrange.solver.params import SolveParams
from arrange.solver.stats import ArcStats
from arrange.solver.types import ExactResult, SolverError, Tour

ALIASES = {
    "CBC": "PULP_CBC_CMD",
    "COIN": "PULP_CBC_CMD",
    "HIGHS": "HiGHS",
    "HIGHS_CMD": "HiGHS_CMD",
    "GUROBI": "GUROBI",
    "GUROBI_CMD": "GUROBI_CMD",
    "CPLEX": "CPLEX_CMD",
    "GLPK": "GLPK_CMD",
    "SCIP": "SCIP_CMD",
    "XPRESS": "XPRESS",
    "COPT": "COPT",
    "MOSEK": "MOSEK",
}


def solver_class_name(name: str) -> str:
    """PuLP's class name for a solver given by a short or full name."""
    return ALIASES.get(name.upper(), name)


def available_solvers() -> list[str]:
    return list(pulp.listSolvers(onlyAvailable=True))


def _make_solver(params: SolveParams, mip: bool, time_limit: float | None) -> pulp.LpSolver:
    cls = solver_class_name(params.pulp.solver)
    if cls not in pulp.listSolvers():
        raise SolverError(f"solver: PuLP does not know a solver named {params.pulp.solver!r} "
                          f"(available here: {', '.join(available_solvers())})")
    kwargs: dict[str, object] = {"msg": bool(params.verbose), "mip": mip}
    if time_limit is not None:
        kwargs["timeLimit"] = max(1.0, math.ceil(time_limit)) if cls == "PULP_CBC_CMD" else max(time_limit, 0.01)
    if mip:
        kwargs["gapRel"] = float(params.rel_gap)
        kwargs["gapAbs"] = 0.0
    if params.threads > 1:
        kwargs["threads"] = int(params.threads)
    solver = pulp.getSolver(cls, **kwargs)
    if not solver.available():
        raise SolverError(f"solver: {params.pulp.solver!r} is not installed or not licensed here "
                          f"(available: {', '.join(available_solvers())})")
    return solver


def solve_arc_model(
    problem: Problem,
    params: SolveParams,
    incumbent: Tour | None,
    deadline: float | None,
) -> ExactResult:
    """Solve the arc model with the PuLP solver `params.pulp.solver` (CBC by default)."""
    max_lp_rounds, max_mip_rounds = params.arcs.max_lp_rounds, params.arcs.max_mip_rounds
    model = ArcModel(problem)
    lp = pulp.LpProblem(problem.name or "arrange", pulp.LpMinimize)
    x = [lp.add_variable(f"x{k}", 0, 1, cat=pulp.LpContinuous) for k in range(model.n_arcs)]
    lp += pulp.lpSum(float(c) * v for c, v in zip(model.cost, x, strict=True))
    rows = model.rows

    def add_row(idx: np.ndarray, val: np.ndarray, lo: float, hi: float) -> None:
        expr = pulp.lpSum(float(a) * x[int(k)] for k, a in zip(idx, val, strict=True))
        if lo == hi:
            lp.addConstraint(expr == lo)
            return
        if math.isfinite(lo):
            lp.addConstraint(expr >= lo)
        if math.isfinite(hi):
            lp.addConstraint(expr <= hi)

    ends = np.append(rows.starts[1:], len(rows.index))
    for r in range(rows.count):
        a, b = rows.starts[r], ends[r]
        add_row(rows.index[a:b], rows.value[a:b], rows.lower[r], rows.upper[r])

    count = {"cuts": 0, "lp_rounds": 0, "mip_solves": 0}

    def add_cuts(sets: list[np.ndarray]) -> None:
        for s in sets:
            idx, val, lo, hi = model.cut_row(s)
            add_row(np.asarray(idx), np.asarray(val), lo, hi)
        count["cuts"] += len(sets)

    def remaining() -> float | None:
        return None if deadline is None else deadline - time.perf_counter()

    def values() -> np.ndarray:
        return np.array([v.varValue if v.varValue is not None else 0.0 for v in x])

    best_tour = incumbent
    best_cost = check(problem, incumbent).cost if incumbent is not None else math.inf
    bound = simple_bound(problem)
    for _ in range(max_lp_rounds):
        left = remaining()
        if left is not None and left <= 0:
            break
        lp.solve(_make_solver(params, mip=False, time_limit=left))
        if lp.status != pulp.LpStatusOptimal:
            break
        count["lp_rounds"] += 1
        bound = max(bound, float(pulp.value(lp.objective)))
        sets = model.separate(values())
        if not sets:
            break
        add_cuts(sets)

    for v in x:
        v.cat = pulp.LpInteger  # bounds stay 0..1; PuLP treats only "Integer" as integral
    proven = False
    message = ""
    for _ in range(max_mip_rounds):
        left = remaining()
        if left is not None and left <= 0:
            message = "time limit reached"
            break
        t0 = time.perf_counter()
        lp.solve(_make_solver(params, mip=True, time_limit=left))
        took = time.perf_counter() - t0
        count["mip_solves"] += 1
        if lp.status == pulp.LpStatusInfeasible:
            message = "the model is infeasible"
            break
        hit_limit = left is not None and took >= 0.95 * left
        finished = lp.sol_status == pulp.LpSolutionOptimal and not hit_limit
        xv = values()
        has_x = lp.sol_status in (pulp.LpSolutionOptimal, pulp.LpSolutionIntegerFeasible)
        tour = model.x_to_tour(xv) if has_x else None
        if tour is None and has_x:
            sets = model.components(xv)
            if sets:
                add_cuts(sets)
                if finished:
                    bound = max(bound, float(pulp.value(lp.objective)))
                    continue
        if tour is not None:
            cost = check(problem, tour).cost
            if cost < best_cost - 1e-9:
                best_tour, best_cost = tour, cost
            if finished:
                bound = max(bound, min(cost, float(pulp.value(lp.objective))))
                proven = best_cost - bound <= max(1e-9, params.rel_gap * best_cost) + 1e-9 * max(1.0, best_cost)
                if not proven:
                    message = "stopped at the requested relative gap"
                break
        message = "time limit reached" if hit_limit else f"solver stopped: {pulp.LpStatus[lp.status]}"
        break
    else:
        message = f"no single tour after {max_mip_rounds} cut rounds"
    if best_tour is not None:
        bound = min(bound, best_cost)
    stats = ArcStats(model.n_arcs, count["cuts"], count["lp_rounds"], mip_solves=count["mip_solves"])
    return ExactResult(best_tour, best_cost, bound, proven, message, stats)
