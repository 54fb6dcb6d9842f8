"""The earlier study's reference model solved with Gurobi, for side-by-side timing beside arrange's exact solver.

Benchmark-only: needs `gurobipy` (the `bench` extra, `pip install -e .[bench]`); the `arrange` package never
imports it. The model is the undirected one on bipartite links of a one-type, one-section problem with as many
placeholders as items: nodes are items 0..n-1, placeholders n..2n-1, start and end; a binary x on every
item-placeholder, start-item and placeholder-end link; degree 2 at items and placeholders, 1 at start and end;
subtour cuts added lazily in a callback on every new incumbent. With a virtual link end-start the chosen links
of a tour form one cycle through all nodes, so a node set S without the start needs x(delta(S)) >= 2, or >= 1
when S holds the end (the virtual link then crosses the cut and counts one). The parts of an incumbent are taken
with the virtual link, so the end always shares the start's part and every cut added has right side 2.
Gurobi runs at its defaults except the threads, gaps, time limit and LazyConstraints=1 set here.

The size-limited licence of the registry package solves models of at most 2,000 variables and 2,000
constraints: the 32-pair instances (1,088 links, 66 degree rows) fit, 100 pairs (10,200 links) do not.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import gurobipy as gp
import numpy as np
from gurobipy import GRB
from scipy.sparse import coo_array
from scipy.sparse.csgraph import connected_components

from arrange.problem import Problem
from arrange.solver import Move, Tour, check

SIZE_LIMIT_ERROR = 10010  # GRB_ERROR_SIZE_LIMIT_EXCEEDED: the licence refuses the model's size
STATUS = {GRB.OPTIMAL: "optimal", GRB.TIME_LIMIT: "feasible", GRB.INTERRUPTED: "feasible",
          GRB.INFEASIBLE: "infeasible"}


class ReferenceRefused(RuntimeError):
    """Gurobi's licence refused the model (too many variables or constraints for the size-limited licence)."""


@dataclass(frozen=True)
class ReferenceResult:
    """Gurobi's answer on the reference model.

    cost: recomputed from the problem by `arrange.solver.check` (math.inf when no valid tour); objective:
    Gurobi's own objective value; bound: Gurobi's best bound; seconds: wall time of model building plus
    optimize (the environment is started before); runtime: Gurobi's Runtime of optimize alone; nodes:
    branch-and-bound nodes; lazy_cuts: subtour cuts added in the callback.
    """

    status: str
    tour: Tour
    cost: float
    objective: float
    bound: float
    seconds: float
    runtime: float
    nodes: float
    lazy_cuts: int
    message: str = ""


@dataclass(frozen=True)
class _Links:
    """Link arrays of the model: endpoints u, v and length of every link; start and end node ids."""

    n: int
    u: np.ndarray
    v: np.ndarray
    cost: np.ndarray
    start: int
    end: int


def _links(problem: Problem) -> _Links:
    """Item-placeholder links (id i*n + p), then start-item (n*n + i), then placeholder-end (n*n + n + p)."""
    if not problem.is_single_type:
        raise ValueError(f"problem.types: the reference model needs one type, got {list(problem.types)}")
    if len(problem.sections) != 1:
        raise ValueError(f"problem.sections: the reference model needs one section, got {list(problem.sections)}")
    n = problem.n_items
    if problem.n_placeholders != n or n < 1:
        raise ValueError(f"problem.placeholders: the reference model needs as many placeholders as items "
                         f"(at least one), got {problem.n_placeholders} for {n} items")
    idx = np.arange(n)
    u = np.concatenate([np.repeat(idx, n), np.full(n, 2 * n), n + idx])
    v = np.concatenate([n + np.tile(idx, n), idx, np.full(n, 2 * n + 1)])
    cost = np.concatenate([np.asarray(problem.d_item_place, dtype=float).ravel(),
                           np.asarray(problem.d_start_item, dtype=float),
                           np.asarray(problem.d_place_end, dtype=float)])
    return _Links(n, u, v, cost, 2 * n, 2 * n + 1)


def _parts(g: _Links, chosen: np.ndarray) -> np.ndarray:
    """Component label of every node under the chosen links plus the virtual link end-start."""
    nodes = 2 * g.n + 2
    u = np.concatenate([g.u[chosen], [g.end]])
    v = np.concatenate([g.v[chosen], [g.start]])
    adj = coo_array((np.ones(len(u)), (u, v)), shape=(nodes, nodes)).tocsr()
    return connected_components(adj, directed=False)[1]


def subtour_cuts(g: _Links, chosen: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """(link ids of delta(S), right side) for every part S of the chosen links plus the virtual link end-start
    that does not hold the start; the right side is 2 - [end in S], 2 for these parts."""
    lab = _parts(g, chosen)
    cuts = []
    for c in np.unique(lab):
        if c == lab[g.start]:
            continue
        inside = lab == c
        crossing = np.flatnonzero(inside[g.u] != inside[g.v])
        cuts.append((crossing, 1.0 if inside[g.end] else 2.0))
    return cuts


def _tour(g: _Links, chosen: np.ndarray) -> Tour | None:
    """Walk the chosen links from start to end; None when they are not one path through every node."""
    n = g.n
    nbr: list[list[int]] = [[] for _ in range(2 * n + 2)]
    for a, b in zip(g.u[chosen].tolist(), g.v[chosen].tolist(), strict=True):
        nbr[a].append(b)
        nbr[b].append(a)
    if len(nbr[g.start]) != 1 or len(nbr[g.end]) != 1:
        return None
    moves: list[Move] = []
    prev, node = g.start, nbr[g.start][0]
    for _ in range(2 * n):
        if node == g.end or len(nbr[node]) != 2:
            break
        nxt = nbr[node][0] if nbr[node][1] == prev else nbr[node][1]
        if node < n:
            moves.append(Move(node, nxt - n))
        prev, node = node, nxt
    if node != g.end or len(moves) != n:
        return None
    return tuple(moves)


def solve_reference(problem: Problem, threads: int = 1, time_limit: float | None = None, mip_gap: float = 0.0,
                    env: gp.Env | None = None) -> ReferenceResult:
    """Solve the reference link model with Gurobi; raises ReferenceRefused when the licence refuses its size.

    `env`: a started Gurobi environment to reuse (one per benchmark run keeps the licence check out of the
    times); without one a quiet environment is started and closed here.
    """
    if threads < 1:
        raise ValueError(f"threads: expected at least 1, got {threads!r}")
    if time_limit is not None and not (time_limit > 0 and math.isfinite(time_limit)):
        raise ValueError(f"time_limit: expected a positive number of seconds, got {time_limit!r}")
    if not 0.0 <= mip_gap < 1.0:
        raise ValueError(f"mip_gap: expected 0 <= mip_gap < 1, got {mip_gap!r}")
    g = _links(problem)
    if env is None:
        with quiet_env() as own:
            return _solve(problem, g, threads, time_limit, mip_gap, own)
    return _solve(problem, g, threads, time_limit, mip_gap, env)


def quiet_env() -> gp.Env:
    """A started Gurobi environment without console output."""
    env = gp.Env(empty=True)
    env.setParam("OutputFlag", 0)
    env.start()
    return env


def _solve(problem: Problem, g: _Links, threads: int, time_limit: float | None, mip_gap: float,
           env: gp.Env) -> ReferenceResult:
    """Build, optimize and read back the model."""
    t0 = time.perf_counter()
    n = g.n
    with gp.Model("reference_links", env=env) as m:
        m.Params.Threads = threads
        m.Params.MIPGap = mip_gap
        m.Params.LazyConstraints = 1
        if time_limit is not None:
            m.Params.TimeLimit = time_limit
        xv = m.addVars(len(g.cost), vtype=GRB.BINARY, obj=g.cost.tolist(), name="x")
        x = [xv[k] for k in range(len(g.cost))]
        m.ModelSense = GRB.MINIMIZE
        incident: list[list[int]] = [[] for _ in range(2 * n + 2)]
        for k, (a, b) in enumerate(zip(g.u.tolist(), g.v.tolist(), strict=True)):
            incident[a].append(k)
            incident[b].append(k)
        for node, links in enumerate(incident):
            rhs = 1.0 if node in (g.start, g.end) else 2.0
            m.addLConstr(gp.LinExpr([1.0] * len(links), [x[k] for k in links]), GRB.EQUAL, rhs, name=f"deg{node}")
        added = [0]

        def on_incumbent(model: gp.Model, where: int) -> None:
            """Cut off every incumbent that is not one path: x(delta(S)) >= 2 for each part S apart from the start."""
            if where != GRB.Callback.MIPSOL:
                return
            vals = np.asarray(model.cbGetSolution(x))
            for crossing, rhs in subtour_cuts(g, np.flatnonzero(vals > 0.5)):
                model.cbLazy(gp.LinExpr([1.0] * len(crossing), [x[k] for k in crossing.tolist()]) >= rhs)
                added[0] += 1

        try:
            m.optimize(on_incumbent)
        except gp.GurobiError as err:
            if err.errno == SIZE_LIMIT_ERROR:
                raise ReferenceRefused(f"Gurobi licence refused the model of {problem.name or 'the problem'}: "
                                       f"{m.NumVars} variables, {m.NumConstrs} constraints ({err})") from err
            raise
        status = STATUS.get(m.Status, "error")
        runtime, nodes, bound = float(m.Runtime), float(m.NodeCount), float(m.ObjBound)
        tour: Tour | None = None
        objective = math.inf
        if m.SolCount > 0:
            objective = float(m.ObjVal)
            tour = _tour(g, np.flatnonzero(np.asarray(m.getAttr("X", x)) > 0.5))
    seconds = time.perf_counter() - t0
    if tour is None:
        msg = "no incumbent" if objective == math.inf else "incumbent is not one path through every node"
        return ReferenceResult("error" if status != "infeasible" else status, (), math.inf, objective, bound,
                               seconds, runtime, nodes, added[0], msg)
    verdict = check(problem, tour)
    if not verdict.feasible:
        return ReferenceResult("error", tour, math.inf, objective, bound, seconds, runtime, nodes, added[0],
                               "infeasible tour: " + "; ".join(verdict.errors))
    return ReferenceResult(status, tour, verdict.cost, objective, bound, seconds, runtime, nodes, added[0])
