"""Peers side by side: arrange's exact solver, OR-tools CP-SAT and SCIP on the same instances, in one run.

Every instance is solved by `arrange.solver.solve(problem, SolveParams(method="mip"))` and, right after it, by
each peer that is installed: CP-SAT with 1 worker and with 2 workers, then SCIP on one thread. Every peer's
tour is checked and its cost recomputed by `arrange.solver.check`; the table says per set how many instances
each proves optimal, its mean and median time, the geometric mean over instances of its time divided by
arrange's, and whether every proven optimum agrees with arrange's within 1e-6 relative.

The peer models, written from the problem's definition (DESIGN.md section 3):

- CP-SAT: one `AddCircuit` over a depot (start and end), the items and the placeholders. Carry arcs item ->
  placeholder of its type, empty arcs placeholder -> item, depot -> item, placeholder -> depot. With several
  sections a placeholder is one node per section of the items that may take it, and empty arcs lead to the same
  or the next section only (so the circuit visits sections in order); placeholders that may stay empty carry a
  self-loop (an optional node), one node at most per placeholder is used. Arc lengths are rounded to integers
  after scaling by S; a tour has 2n + 1 arcs, each off by at most 1/2, so (objective bound - (2n + 1) / 2) / S
  is a proven lower bound on the real optimum. S is chosen so that this interval is at most 1e-7 of a lower
  bound on the cost (the farthest item's start-item-end detour, or the sum of the shortest carries), and the
  reported cost is the CP-SAT tour's real cost from `check`: "proven" means CP-SAT's status OPTIMAL and real
  cost minus the proven bound at most 1e-7 of the cost.
- SCIP, one type, one section and as many placeholders as items (the study's sets): the earlier study's
  reference model, as in benchmarks/gurobi_reference.py: a binary on every undirected link item-placeholder,
  start-item and placeholder-end, degree 2 at items and placeholders and 1 at start and end, and subtour cuts
  x(delta(S)) >= 2 added lazily by a constraint handler on integral solutions only.
- SCIP, types, spare placeholders or sections (time-frame, chess, packing): the undirected multi-type model of
  the paper is not exact (DESIGN.md section 5), so a directed arc model with the same arcs as the CP-SAT
  circuit: in- and out-degree 1 at items, in = out <= 1 at placeholder nodes and at most one used node per
  placeholder, one arc out of the start and into the end; lazy cuts x(delta-in(S)) >= 1 for every cycle S
  that misses the start.

SCIP runs with limits/gap = limits/absgap = 0 and one LP thread; CP-SAT with relative and absolute gap 0,
`num_workers` 1 or 2, random seed 0. Times are wall-clock: arrange's whole `solve` call (its heuristic start
included), a peer's model building plus solve. One time limit per instance applies to all alike: 30 s, 60 s
at 100 pairs (`--time-limit` for all sets). arrange and SCIP solve every instance; CP-SAT solves every
time-frame, chess and packing instance but only the first 6 of each 32-pair set and the first 3 at 100 and
200 pairs (`--cpsat-first`): it proves few of these within the limit, and each stopped run costs the limit
twice (1 and 2 workers), so all of them would take the run far past two hours on 2 cores.

Fresh-process times, on the first `--fresh K` instances of each set: `arrange solve FILE --json` as a
subprocess for arrange, and `python benchmarks/peers.py one PEER FILE` for a peer (the same file loading, the
peer's import, model building, solve and check, JSON printed), each timed from spawn to exit and run only
where the solver proved the instance in-process (a stopped run would time the limit). The table splits the
fresh time into start-up (wall less the solve time the process measured itself) and the first solve's extra
over the warm in-process one (lazy imports, compiled kernels loaded on first use).

Peers are imported here only, never by `arrange`; a peer that is not installed skips its column with a message.
Install them with the benchmark extra, `pip install -e .[bench]`.

    .venv/bin/python benchmarks/peers.py --sets tf46 32ic --limit 5 --time-limit 10 --fresh 2 --no-write
    .venv/bin/python benchmarks/peers.py                # every set, the full table (hours)
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from arrange import datasets
from arrange.problem import Problem, load, load_author_all, load_author_csv, write_text_atomic
from arrange.solver import Move, SolveParams, Tour, check, solve

HERE = Path(__file__).resolve().parent
OUT = HERE / "peers.md"
AGREE_TOL = 1e-6  # relative: two proven optima count as equal within this
CERTIFY_TOL = 1e-7  # relative: CP-SAT's rounding interval (real cost - proven bound) must be within this
SCIP_TOL = 1e-9  # relative: SCIP's own bound may sit this far above the real cost of its tour (float noise)
INSTALL_HINT = "install the benchmark extra: pip install -e .[bench]"


# --- outcomes ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PeerResult:
    """One solver's answer on one instance.

    status: optimal (proven), feasible (stopped with a tour), timeout (stopped without one), error;
    cost: the tour's real cost from `check` (inf without a valid tour); bound: a proven lower bound on the
    real optimum (-inf when none); seconds: wall time of model building plus solve; solver_seconds: the
    solver's own run time.
    """

    status: str
    tour: Tour
    cost: float
    bound: float
    seconds: float
    solver_seconds: float
    message: str = ""

    @property
    def proven(self) -> bool:
        return self.status == "optimal" and math.isfinite(self.cost)

    def to_dict(self) -> dict[str, object]:
        def num(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {"status": self.status, "cost": num(self.cost), "bound": num(self.bound), "seconds": self.seconds,
                "solver_seconds": self.solver_seconds, "message": self.message,
                "tour": [[m.item, m.placeholder] for m in self.tour]}


def _checked(problem: Problem, status: str, tour: Tour | None, bound: float, t0: float, solver_seconds: float,
             message: str = "") -> PeerResult:
    """A PeerResult whose cost comes from `check`; an invalid tour becomes an error naming the broken rules."""
    seconds = time.perf_counter() - t0
    if tour is None:
        return PeerResult("timeout" if status == "feasible" else status, (), math.inf, bound, seconds,
                          solver_seconds, message or "no tour")
    verdict = check(problem, tour)
    if not verdict.feasible:
        return PeerResult("error", tour, math.inf, bound, seconds, solver_seconds,
                          "invalid tour: " + "; ".join(verdict.errors))
    return PeerResult(status, tour, verdict.cost, bound, seconds, solver_seconds, message)


# --- the graph both peers' arc models share ------------------------------------------------------------------


@dataclass(frozen=True)
class ArcGraph:
    """Nodes and directed arcs of the joint problem, sections resolved.

    Node 0 is the depot (start and end), nodes 1..n the items, then one node per (placeholder, section rank)
    that an item of the placeholder's type and of that section could fill. Arcs tail -> head with their
    lengths; `optional[k]` says whether placeholder node k may stay empty (needs a self-loop in a circuit);
    `groups` lists, per placeholder, its nodes, and `exact_one` whether one of them must be used (its type has
    no spare placeholder).
    """

    n: int
    place_of: np.ndarray  # node -> placeholder index (-1 for the depot and items)
    tail: np.ndarray
    head: np.ndarray
    length: np.ndarray
    optional: np.ndarray  # per node, bool
    groups: tuple[tuple[int, ...], ...]
    exact_one: tuple[bool, ...]

    @property
    def n_nodes(self) -> int:
        return len(self.place_of)


def arc_graph(problem: Problem) -> ArcGraph:
    """Carry arcs item -> placeholder node of its type and section, empty arcs placeholder node -> item of the
    same or the next section, depot -> item of the first section, placeholder node of the last section -> depot."""
    n = problem.n_items
    rank = np.asarray(problem.item_section_rank)
    last = len(problem.sections) - 1
    items_of: dict[str, list[int]] = {}
    for i, it in enumerate(problem.items):
        items_of.setdefault(it.type, []).append(i)
    place_count: dict[str, int] = {}
    for ph in problem.placeholders:
        place_count[ph.type] = place_count.get(ph.type, 0) + 1
    place_of = [-1] * (n + 1)
    node_rank = [-1] * (n + 1)
    groups: list[tuple[int, ...]] = []
    exact: list[bool] = []
    for p, ph in enumerate(problem.placeholders):
        its = items_of.get(ph.type, [])
        if not its:
            continue  # no item may ever stand here
        nodes = []
        for r in sorted({int(rank[i]) for i in its}):
            nodes.append(len(place_of))
            place_of.append(p)
            node_rank.append(r)
        groups.append(tuple(nodes))
        exact.append(place_count[ph.type] == len(its))
    optional = np.zeros(len(place_of), dtype=bool)
    for nodes, ex in zip(groups, exact, strict=True):
        if len(nodes) > 1 or not ex:
            optional[list(nodes)] = True
    item_xy, place_xy = problem.item_xy, problem.place_xy
    tails: list[np.ndarray] = []
    heads: list[np.ndarray] = []
    lengths: list[np.ndarray] = []

    def add(t: np.ndarray, h: np.ndarray, d: np.ndarray) -> None:
        tails.append(np.asarray(t, dtype=np.int64))
        heads.append(np.asarray(h, dtype=np.int64))
        lengths.append(np.asarray(d, dtype=float))

    first = np.flatnonzero(rank == 0)
    add(np.zeros(len(first)), first + 1, problem.d_start_item[first])
    pnodes = np.arange(n + 1, len(place_of))
    pidx = np.asarray(place_of)[pnodes]
    prank = np.asarray(node_rank)[pnodes]
    ptype = np.array([problem.placeholders[p].type for p in pidx], dtype=object)
    itype = np.array([it.type for it in problem.items], dtype=object)
    # carry: item i -> node (p, rank i) of its type
    carry = (itype[:, None] == ptype[None, :]) & (rank[:, None] == prank[None, :])
    ci, ck = np.nonzero(carry)
    add(ci + 1, pnodes[ck], problem.d_item_place[ci, pidx[ck]])
    # empty: node (p, r) -> item j of rank r or r + 1
    step = rank[None, :] - prank[:, None]
    ek, ej = np.nonzero((step == 0) | (step == 1))
    diff = place_xy[pidx[ek]] - item_xy[ej]
    add(pnodes[ek], ej + 1, np.sqrt(np.einsum("ij,ij->i", diff, diff)))
    # back to the depot from the last section's nodes
    lk = np.flatnonzero(prank == last)
    add(pnodes[lk], np.zeros(len(lk)), problem.d_place_end[pidx[lk]])
    return ArcGraph(n, np.asarray(place_of), np.concatenate(tails), np.concatenate(heads),
                    np.concatenate(lengths), optional, tuple(groups), tuple(exact))


def walk(graph: ArcGraph, chosen: np.ndarray) -> Tour | None:
    """The tour of the chosen arcs followed from the depot; None unless they lead back to it through every item."""
    nxt = {int(t): int(h) for t, h in zip(graph.tail[chosen], graph.head[chosen], strict=True)}
    moves: list[Move] = []
    node = nxt.get(0)
    for _ in range(graph.n_nodes):
        if node is None or node == 0:
            break
        after = nxt.get(node)
        if 1 <= node <= graph.n:
            if after is None or after <= graph.n:
                return None
            moves.append(Move(node - 1, int(graph.place_of[after])))
        node = after
    return tuple(moves) if node == 0 and len(moves) == graph.n else None


def cost_floor(problem: Problem) -> float:
    """A lower bound on every tour's cost: the farthest item's detour start -> item -> end, or the sum over
    items of the shortest carry into a placeholder of its type, whichever is larger."""
    detour = float(np.max(problem.d_start_item + np.linalg.norm(problem.item_xy - np.asarray(problem.end), axis=1)))
    carry = float(np.sum(np.where(problem.compatible, problem.d_item_place, np.inf).min(axis=1)))
    return max(detour, carry)


# --- OR-tools CP-SAT ---------------------------------------------------------------------------------------


def cpsat_scale(problem: Problem) -> float:
    """Scale S of the arc lengths: the rounding interval (2n + 1) / S is at most CERTIFY_TOL of the cost floor."""
    floor = cost_floor(problem)
    if not floor > 0:
        floor = 1e-3  # every item at the start and on a placeholder: any scale proves the (tiny) optimum
    return (2 * problem.n_items + 1) / (CERTIFY_TOL * floor)


def solve_cpsat(problem: Problem, workers: int = 1, time_limit: float | None = None, seed: int = 0) -> PeerResult:
    """The joint problem as one CP-SAT circuit with integer (scaled, rounded) arc lengths; see the module text."""
    from ortools.sat.python import cp_model

    t0 = time.perf_counter()
    g = arc_graph(problem)
    scale = cpsat_scale(problem)
    weight = np.rint(g.length * scale).astype(np.int64)
    m = cp_model.CpModel()
    lits = [m.NewBoolVar("") for _ in range(len(weight))]
    arcs = [(int(t), int(h), lit) for t, h, lit in zip(g.tail, g.head, lits, strict=True)]
    used: dict[int, cp_model.IntVar] = {}
    for k in np.flatnonzero(g.optional).tolist():
        skip = m.NewBoolVar("")
        arcs.append((k, k, skip))
        used[k] = skip.Not()
    m.AddCircuit(arcs)
    for nodes, exact in zip(g.groups, g.exact_one, strict=True):
        opt = [used[k] for k in nodes if k in used]
        if len(opt) < len(nodes):
            continue  # a mandatory node: the circuit visits it anyway
        if exact:
            m.AddExactlyOne(opt)
        elif len(opt) > 1:
            m.AddAtMostOne(opt)
    m.Minimize(cp_model.LinearExpr.WeightedSum(lits, weight.tolist()))
    s = cp_model.CpSolver()
    s.parameters.num_workers = workers
    s.parameters.random_seed = seed
    s.parameters.relative_gap_limit = 0.0
    s.parameters.absolute_gap_limit = 0.0
    if time_limit is not None:
        s.parameters.max_time_in_seconds = time_limit
    st = s.Solve(m)
    wall = float(s.WallTime())
    if st == cp_model.INFEASIBLE:
        return _checked(problem, "error", None, math.inf, t0, wall, "CP-SAT: infeasible")
    if st not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return _checked(problem, "feasible", None, -math.inf, t0, wall, f"CP-SAT: {s.StatusName(st)}")
    chosen = np.flatnonzero(np.array([s.BooleanValue(v) for v in lits], dtype=bool))
    bound = (float(s.BestObjectiveBound()) - (2 * problem.n_items + 1) / 2) / scale
    res = _checked(problem, "optimal" if st == cp_model.OPTIMAL else "feasible", walk(g, chosen), bound, t0, wall)
    if res.status == "optimal" and res.cost - bound > CERTIFY_TOL * res.cost:
        return PeerResult("feasible", res.tour, res.cost, bound, res.seconds, wall,
                          f"rounding interval {res.cost - bound:.2e} above {CERTIFY_TOL:g} of the cost")
    return res


# --- SCIP --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LinkGraph:
    """Undirected links of the study's model: item-placeholder (i * n + p), start-item, placeholder-end.
    Nodes: items 0..n-1, placeholders n..2n-1, start 2n, end 2n + 1."""

    n: int
    u: np.ndarray
    v: np.ndarray
    length: np.ndarray

    @property
    def start(self) -> int:
        return 2 * self.n

    @property
    def end(self) -> int:
        return 2 * self.n + 1


def link_model_applies(problem: Problem) -> bool:
    """The study's link model is exact on one type, one section and as many placeholders as items."""
    return problem.is_single_type and len(problem.sections) == 1 and problem.n_placeholders == problem.n_items


def link_graph(problem: Problem) -> LinkGraph:
    """Every link of the study's model with its length."""
    n = problem.n_items
    idx = np.arange(n)
    u = np.concatenate([np.repeat(idx, n), np.full(n, 2 * n), n + idx])
    v = np.concatenate([n + np.tile(idx, n), idx, np.full(n, 2 * n + 1)])
    length = np.concatenate([np.asarray(problem.d_item_place).ravel(), problem.d_start_item, problem.d_place_end])
    return LinkGraph(n, u, v, length)


def _components(n_nodes: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Component label of every node of the graph with edges u-v (union-find)."""
    parent = list(range(n_nodes))

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in zip(u.tolist(), v.tolist(), strict=True):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[ra] = rb
    return np.array([root(a) for a in range(n_nodes)])


def link_cuts(g: LinkGraph, chosen: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """(links crossing S, 2) for every part S of the chosen links that holds neither start nor end, the end
    joined to the start by a virtual link (a tour is one cycle through every node with it)."""
    lab = _components(2 * g.n + 2, np.append(g.u[chosen], g.end), np.append(g.v[chosen], g.start))
    cuts = []
    for c in np.unique(lab).tolist():
        if c == lab[g.start]:
            continue
        inside = lab == c
        cuts.append((np.flatnonzero(inside[g.u] != inside[g.v]), 2.0))
    return cuts


def link_tour(g: LinkGraph, chosen: np.ndarray) -> Tour | None:
    """The chosen links walked from the start; None when they are not one path start ... end through all."""
    nbr: list[list[int]] = [[] for _ in range(2 * g.n + 2)]
    for a, b in zip(g.u[chosen].tolist(), g.v[chosen].tolist(), strict=True):
        nbr[a].append(b)
        nbr[b].append(a)
    if len(nbr[g.start]) != 1:
        return None
    moves: list[Move] = []
    prev, node = g.start, nbr[g.start][0]
    while node < 2 * g.n and len(nbr[node]) == 2 and len(moves) <= g.n:
        nxt = nbr[node][0] if nbr[node][1] == prev else nbr[node][1]
        if node < g.n:
            moves.append(Move(node, nxt - g.n))
        prev, node = node, nxt
    return tuple(moves) if node == g.end and len(moves) == g.n else None


def arc_cuts(g: ArcGraph, chosen: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """(arcs entering S, 1) for every cycle S of the chosen arcs that misses the depot."""
    lab = _components(g.n_nodes, g.tail[chosen], g.head[chosen])
    used = np.zeros(g.n_nodes, dtype=bool)
    used[g.tail[chosen]] = True
    cuts = []
    for c in np.unique(lab[used]).tolist():
        if c == lab[0]:
            continue
        inside = lab == c
        cuts.append((np.flatnonzero(~inside[g.tail] & inside[g.head]), 1.0))
    return cuts


def solve_scip(problem: Problem, time_limit: float | None = None, seed: int = 0) -> PeerResult:
    """SCIP on the study's link model (one type, one section, n = m) or on the directed arc model otherwise;
    subtour cuts added lazily by a constraint handler on integral solutions."""
    from pyscipopt import SCIP_RESULT, Conshdlr, Model, quicksum

    t0 = time.perf_counter()
    links = link_model_applies(problem)
    lg = link_graph(problem) if links else None
    ag = None if links else arc_graph(problem)
    m = Model()
    m.hideOutput()
    m.setParam("limits/gap", 0.0)
    m.setParam("limits/absgap", 0.0)
    m.setParam("lp/threads", 1)
    m.setParam("randomization/randomseedshift", seed)
    if time_limit is not None:
        m.setParam("limits/time", time_limit)
    length = lg.length if lg is not None else ag.length  # type: ignore[union-attr]
    x = [m.addVar(vtype="B", obj=float(c)) for c in length.tolist()]
    if lg is not None:
        incident: list[list[int]] = [[] for _ in range(2 * lg.n + 2)]
        for k, (a, b) in enumerate(zip(lg.u.tolist(), lg.v.tolist(), strict=True)):
            incident[a].append(k)
            incident[b].append(k)
        for node, ks in enumerate(incident):
            m.addCons(quicksum(x[k] for k in ks) == (1 if node >= 2 * lg.n else 2))
    else:
        assert ag is not None
        outs: list[list[int]] = [[] for _ in range(ag.n_nodes)]
        ins: list[list[int]] = [[] for _ in range(ag.n_nodes)]
        for k, (a, b) in enumerate(zip(ag.tail.tolist(), ag.head.tolist(), strict=True)):
            outs[a].append(k)
            ins[b].append(k)
        for node in range(ag.n + 1):  # the depot and the items: one arc out, one in
            m.addCons(quicksum(x[k] for k in outs[node]) == 1)
            m.addCons(quicksum(x[k] for k in ins[node]) == 1)
        for node in range(ag.n + 1, ag.n_nodes):
            m.addCons(quicksum(x[k] for k in outs[node]) == quicksum(x[k] for k in ins[node]))
        for nodes, exact in zip(ag.groups, ag.exact_one, strict=True):
            into = quicksum(x[k] for nd in nodes for k in ins[nd])
            m.addCons(into == 1 if exact else into <= 1)

    def violated(sol: object) -> list[tuple[np.ndarray, float]]:
        vals = np.array([m.getSolVal(sol, v) for v in x])
        chosen = np.flatnonzero(vals > 0.5)
        return link_cuts(lg, chosen) if lg is not None else arc_cuts(ag, chosen)  # type: ignore[arg-type]

    class Subtours(Conshdlr):
        """Lazy subtour cuts: checked on every candidate solution, added when an integral LP solution has a
        cycle apart from the start (links) or the depot (arcs)."""

        added = 0

        def conscheck(self, constraints, solution, checkintegrality, checklprows, printreason, completely):
            return {"result": SCIP_RESULT.INFEASIBLE if violated(solution) else SCIP_RESULT.FEASIBLE}

        def _enforce(self) -> dict[str, object]:
            cuts = violated(None)
            for ks, rhs in cuts:
                self.model.addCons(quicksum(x[k] for k in ks.tolist()) >= rhs)
                Subtours.added += 1
            return {"result": SCIP_RESULT.CONSADDED if cuts else SCIP_RESULT.FEASIBLE}

        def consenfolp(self, constraints, nusefulconss, solinfeasible):
            return self._enforce()

        def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible):
            return self._enforce()

        def conslock(self, constraint, locktype, nlockspos, nlocksneg):
            for v in x:  # the cuts have positive coefficients: lowering any x may violate one
                self.model.addVarLocksType(v, locktype, nlockspos, nlocksneg)

    m.includeConshdlr(Subtours(), "subtours", "lazy subtour cuts", enfopriority=-1, chckpriority=-1,
                      needscons=False)
    m.optimize()
    status = m.getStatus()
    solver_seconds = float(m.getSolvingTime())
    bound = float(m.getDualbound())
    if m.getNSols() == 0:
        return _checked(problem, "feasible" if status in ("timelimit", "userinterrupt") else "error", None, bound,
                        t0, solver_seconds, f"SCIP: {status}")
    sol = m.getBestSol()
    chosen = np.flatnonzero(np.array([m.getSolVal(sol, v) for v in x]) > 0.5)
    tour = link_tour(lg, chosen) if lg is not None else walk(ag, chosen)  # type: ignore[arg-type]
    res = _checked(problem, "optimal" if status == "optimal" else "feasible", tour, bound, t0, solver_seconds,
                   "" if status == "optimal" else f"SCIP: {status}")
    if res.status == "optimal" and bound > res.cost * (1 + SCIP_TOL):
        return PeerResult("error", res.tour, res.cost, bound, res.seconds, solver_seconds,
                          f"SCIP's bound {bound:.9f} above its tour's real cost {res.cost:.9f}")
    return res


# --- the solvers side by side ------------------------------------------------------------------------------

PEERS = ("cpsat1", "cpsat2", "scip")
SOLVERS = ("arrange", *PEERS)
LABEL = {"arrange": "arrange (HiGHS)", "cpsat1": "CP-SAT, 1 worker", "cpsat2": "CP-SAT, 2 workers",
         "scip": "SCIP, 1 thread"}
MODULE = {"cpsat1": "ortools.sat.python.cp_model", "cpsat2": "ortools.sat.python.cp_model", "scip": "pyscipopt"}


def missing(peer: str) -> str | None:
    """Why a peer cannot run here (its package is not installed), or None when it can."""
    try:
        __import__(MODULE[peer])
    except ImportError as err:
        return f"{LABEL[peer]}: {MODULE[peer].split('.')[0]} is not installed ({err}); column skipped; {INSTALL_HINT}"
    return None


def run_solver(name: str, problem: Problem, time_limit: float | None) -> PeerResult:
    """One solve by arrange or a peer, timed on the wall clock around the whole call."""
    if name == "cpsat1":
        return solve_cpsat(problem, 1, time_limit)
    if name == "cpsat2":
        return solve_cpsat(problem, 2, time_limit)
    if name == "scip":
        return solve_scip(problem, time_limit)
    if name != "arrange":
        raise ValueError(f"solver: unknown solver {name!r} (choose from {', '.join(SOLVERS)})")
    t0 = time.perf_counter()
    sol = solve(problem, SolveParams(method="mip", time_limit=time_limit))
    seconds = time.perf_counter() - t0
    status = sol.status if sol.status in ("optimal", "feasible") else "error"
    if not sol.tour:
        status = "timeout" if sol.status == "feasible" else status
    return PeerResult(status, sol.tour, sol.cost, sol.bound, seconds, sol.seconds, sol.message)


# --- instances ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Instance:
    """One problem with the file (and experiment) a fresh process reads it from."""

    name: str
    problem: Problem
    file: Path
    experiment: int | None = None

    def cli_args(self) -> list[str]:
        return [str(self.file)] + ([] if self.experiment is None else ["--experiment", str(self.experiment)])


@dataclass(frozen=True)
class SetSpec:
    """A benchmark set: where its instances are, the default time limit per instance, and on how many of its
    first instances CP-SAT runs (None: all; CP-SAT rarely proves these sizes, and every stop costs the limit)."""

    key: str
    title: str
    time_limit: float
    cpsat_first: int | None = None
    folder: str = ""
    author_tag: str = ""


SETS = {s.key: s for s in (
    SetSpec("tf46", "time-frame set: 16 items, 18 placeholders, one type, 6 sections", 30.0, folder="timeframe46"),
    SetSpec("chess", "typed chess set: 32 pieces, 12 types", 30.0, folder="typed/chess"),
    SetSpec("packing", "typed packing set: 12-20 objects, 3-5 classes, spare compartments", 30.0,
            folder="typed/packing"),
    SetSpec("32ic", "the study's 32-pair set 32_ic", 30.0, cpsat_first=6, author_tag="32_ic"),
    SetSpec("32xq", "the study's 32-pair set 32_xq", 30.0, cpsat_first=6, author_tag="32_xq"),
    SetSpec("100", "the study's 100-pair set", 60.0, cpsat_first=3, author_tag="100"),
    # SCIP needs 10-120 s here: 30 s keeps the whole run within about 90 minutes on 2 shared cores
    SetSpec("200", "the study's 200-pair set", 30.0, cpsat_first=3, author_tag="200"),
)}


def instances(spec: SetSpec, limit: int | None) -> list[Instance]:
    """The set's instances in file (experiment) order, the first `limit` of them when given."""
    if spec.folder:
        files = sorted(glob.glob(str(datasets.path(*spec.folder.split("/")) / "*.json")))
        out = [Instance(Path(f).stem, load(f), Path(f)) for f in files[:limit]]
    else:
        f = datasets.author_csv(spec.author_tag)
        probs = load_author_all(f)
        out = [Instance(f"{spec.key}#{e}", probs[e], f, e) for e in sorted(probs)[:limit]]
    if not out:
        raise SystemExit(f"set {spec.key}: no instances found")
    return out


# --- one run -----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Row:
    """Every solver's answer on one instance (a peer absent when it did not run there)."""

    name: str
    results: dict[str, PeerResult]

    def agrees(self, peer: str) -> bool | None:
        """Both proven optimal: do the optima agree within AGREE_TOL relative? None unless both are proven."""
        a, b = self.results.get("arrange"), self.results.get(peer)
        if a is None or b is None or not (a.proven and b.proven):
            return None
        return abs(a.cost - b.cost) <= AGREE_TOL * abs(a.cost)

    def undercuts(self, peer: str) -> bool:
        """The peer's tour is cheaper than arrange's proven optimum by more than AGREE_TOL (arrange wrong)."""
        a, b = self.results.get("arrange"), self.results.get(peer)
        return bool(a and b and a.proven and math.isfinite(b.cost) and b.cost < a.cost * (1 - AGREE_TOL))


@dataclass(frozen=True)
class Fresh:
    """One fresh-process solve: wall time from spawn to exit, and what the process printed (its status, cost
    and the solve time it measured itself, so that wall - inner is the start-up: imports, reading, printing)."""

    name: str
    solver: str
    seconds: float
    status: str
    cost: float
    inner: float


@dataclass(frozen=True)
class SetRun:
    """All rows of one set, its time limit, the fresh-process sample and how long the set took."""

    spec: SetSpec
    time_limit: float
    cpsat_first: int | None
    rows: list[Row]
    fresh: list[Fresh] = field(default_factory=list)
    wall: float = 0.0


def warm_up(solvers: Sequence[str]) -> None:
    """One small solve per solver before timing, so that imports and one-time compilation are not charged."""
    tiny = load(datasets.path("typed", "tiny", "tiny_12.json"))
    single = load_author_csv(datasets.author_csv("32_ic"), 1000)
    for name in solvers:
        run_solver(name, tiny, 10.0)
    run_solver("arrange", single, 10.0)


def solve_set(spec: SetSpec, solvers: Sequence[str], limit: int | None, time_limit: float,
              cpsat_first: int | None) -> SetRun:
    """Every instance by arrange, then by each peer right after it (machine load hits all alike)."""
    t0 = time.perf_counter()
    rows = []
    for k, inst in enumerate(instances(spec, limit)):
        res: dict[str, PeerResult] = {}
        for name in solvers:
            if name.startswith("cpsat") and cpsat_first is not None and k >= cpsat_first:
                continue
            res[name] = run_solver(name, inst.problem, time_limit)
        row = Row(inst.name, res)
        rows.append(row)
        a = res["arrange"]
        parts = [f"{inst.name:14s} arrange {a.status} {a.cost:.9f} {a.seconds:7.3f} s"]
        for name in solvers[1:]:
            r = res.get(name)
            if r is None:
                continue
            flag = {None: "", True: "", False: " DISAGREE"}[row.agrees(name)] + (" CHEAPER" if row.undercuts(name)
                                                                                  else "")
            parts.append(f"{name} {r.status} {r.cost - a.cost:+.1e} {r.seconds:7.3f} s{flag}")
        print(" | ".join(parts), flush=True)
    return SetRun(spec, time_limit, cpsat_first, rows, wall=time.perf_counter() - t0)


def fresh_command(name: str, inst: Instance, time_limit: float) -> list[str]:
    """The command a user would run for one solve in a new process."""
    if name == "arrange":
        exe = Path(sys.executable).with_name("arrange")
        base = [str(exe)] if exe.exists() else [sys.executable, "-m", "arrange.cli"]
        return [*base, "solve", *inst.cli_args(), "--json", "--time-limit", f"{time_limit:g}"]
    return [sys.executable, str(Path(__file__).resolve()), "one", name, *inst.cli_args(),
            "--time-limit", f"{time_limit:g}"]


def fresh_runs(run: SetRun, solvers: Sequence[str], sample: int) -> list[Fresh]:
    """Fresh-process solves of the set's first `sample` instances, by every solver that proved the instance
    in-process (a run that stops at the limit would time the limit, not the solver)."""
    if sample <= 0:
        return []
    insts = instances(run.spec, sample)
    out = []
    for inst, row in zip(insts, run.rows, strict=False):
        for name in solvers:
            r = row.results.get(name)
            if r is None or not r.proven:
                continue
            cmd = fresh_command(name, inst, run.time_limit)
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            seconds = time.perf_counter() - t0
            try:
                doc = json.loads(proc.stdout.strip().splitlines()[-1])
                status, cost = str(doc["status"]), float(doc["cost"] if doc["cost"] is not None else math.inf)
                inner = float(doc["seconds"])
            except (IndexError, KeyError, TypeError, ValueError):
                status, cost, inner = "error", math.inf, math.nan
                print(f"fresh {name} {inst.name}: exit {proc.returncode}: {proc.stderr.strip()[-400:]}", flush=True)
            out.append(Fresh(inst.name, name, seconds, status, cost, inner))
            print(f"fresh {inst.name:14s} {name:8s} {status} {cost:.9f} {seconds:7.3f} s (solve {inner:.3f} s)",
                  flush=True)
    return out


# --- the table ---------------------------------------------------------------------------------------------


def geomean(xs: Sequence[float]) -> float:
    return math.exp(statistics.fmean(math.log(x) for x in xs)) if xs else math.nan


def _f(x: float, nd: int = 3) -> str:
    return "-" if not math.isfinite(x) else f"{x:.{nd}f}"


def _ratio(x: float) -> str:
    if not math.isfinite(x):
        return "-"
    return f"{x:.3g}" if x < 10 else f"{x:,.0f}"


@dataclass(frozen=True)
class Stats:
    """One solver's figures on one set."""

    ran: int
    proven: int
    mean: float
    median: float
    arrange_mean: float
    ratio: float  # geometric mean of per-instance peer / arrange times, instances both proved
    ratio_all: float  # the same over every instance the peer ran, stopped runs at their time (a lower bound)
    both: int
    agree: int
    undercut: int


def stats(run: SetRun, name: str) -> Stats | None:
    """Figures of one solver on one set; None when it did not run there."""
    rows = [r for r in run.rows if name in r.results]
    if not rows:
        return None
    t = [r.results[name].seconds for r in rows]
    at = [r.results["arrange"].seconds for r in rows]
    both = [r for r in rows if r.results[name].proven and r.results["arrange"].proven]
    ratio = geomean([r.results[name].seconds / r.results["arrange"].seconds for r in both])
    ratio_all = geomean([r.results[name].seconds / r.results["arrange"].seconds for r in rows])
    return Stats(len(rows), sum(r.results[name].proven for r in rows), statistics.fmean(t), statistics.median(t),
                 statistics.fmean(at), ratio, ratio_all, len(both), sum(bool(r.agrees(name)) for r in both),
                 sum(r.undercuts(name) for r in rows))


def agreement(s: Stats, name: str) -> str:
    if name == "arrange":
        return "(reference)"
    if s.both == 0:
        return "- (none both proven)"
    return f"yes, {s.agree}/{s.both}" if s.agree == s.both else f"NO: {s.both - s.agree} of {s.both} differ"


def set_table(run: SetRun, solvers: Sequence[str]) -> list[str]:
    """Markdown lines of one set: the in-process table, the fresh-process table, the unproven instances."""
    n = len(run.rows)
    cp = "" if run.cpsat_first is None or run.cpsat_first >= n else \
        f"; CP-SAT on the first {run.cpsat_first} instances only"
    lines = [f"### {run.spec.key}: {run.spec.title}", "",
             f"{n} instances, time limit {run.time_limit:g} s per instance and solver{cp}; {run.wall:.0f} s for the "
             "set.", "",
             "| solver | ran | proven optimal | mean s | median s | arrange mean s (same instances) "
             "| time / arrange's (geo-mean, both proven) | incl. stopped runs | optima agree (1e-6) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for name in solvers:
        s = stats(run, name)
        if s is None:
            continue
        lines.append(f"| {LABEL[name]} | {s.ran} | {s.proven} | {_f(s.mean)} | {_f(s.median)} | {_f(s.arrange_mean)} "
                     f"| {_ratio(s.ratio) if name != 'arrange' else '1'} "
                     f"| {(_ratio(s.ratio_all) if s.proven < s.ran else '=') if name != 'arrange' else ''} "
                     f"| {agreement(s, name)} |")
    lines.append("")
    under = [(r.name, name) for r in run.rows for name in solvers if r.undercuts(name)]
    if under:
        lines += ["Peer tours cheaper than arrange's proven optimum (arrange wrong): "
                  + ", ".join(f"{a} ({b})" for a, b in under), ""]
    stopped = {name: [r.name for r in run.rows if name in r.results and not r.results[name].proven]
               for name in solvers}
    notes = [f"{LABEL[k]}: {', '.join(v)}" for k, v in stopped.items() if v and len(v) <= 12]
    notes += [f"{LABEL[k]}: {len(v)} instances" for k, v in stopped.items() if len(v) > 12]
    if notes:
        lines += ["Not proven within the limit: " + "; ".join(notes) + ".", ""]
    if run.fresh:
        lines += fresh_table(run, solvers)
    return lines


def fresh_table(run: SetRun, solvers: Sequence[str]) -> list[str]:
    """Markdown lines of the fresh-process sample of one set."""
    inproc = {(r.name, k): v.seconds for r in run.rows for k, v in r.results.items()}
    arr = {f.name: f.seconds for f in run.fresh if f.solver == "arrange" and f.status == "optimal"}
    lines = ["Fresh process, on the first instances of the set that the solver proved in-process: spawn to exit. "
             "Start-up is that time less the solve time the process measured itself (interpreter, imports, reading "
             "the file, printing); first solve is the process's own solve time less the in-process (warm) one "
             "(one-time work inside the solve: lazy imports, loading compiled kernels; noise for long solves):", "",
             "| solver | runs | fresh mean s | fresh median s | in-process mean s (same) | start-up, median s "
             "| first solve extra, median s | fresh time / arrange's fresh (geo-mean) | same optimum as in-process |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for name in solvers:
        fs = [f for f in run.fresh if f.solver == name]
        if not fs:
            continue
        t = [f.seconds for f in fs]
        ins = [inproc[(f.name, name)] for f in fs]
        timed = all(math.isfinite(f.inner) for f in fs)
        over = statistics.median([f.seconds - f.inner for f in fs]) if timed else math.nan
        first = statistics.median([f.inner - b for f, b in zip(fs, ins, strict=True)]) if timed else math.nan
        ratios = [f.seconds / arr[f.name] for f in fs if f.name in arr and f.status == "optimal"]
        costs = {r.name: r.results[name].cost for r in run.rows if name in r.results}
        same = sum(f.status == "optimal" and abs(f.cost - costs[f.name]) <= AGREE_TOL * costs[f.name] for f in fs)
        lines.append(f"| {LABEL[name]} | {len(fs)} | {_f(statistics.fmean(t))} | {_f(statistics.median(t))} "
                     f"| {_f(statistics.fmean(ins))} | {_f(over)} | {_f(first)} "
                     f"| {_ratio(geomean(ratios)) if name != 'arrange' else '1'} | {same}/{len(fs)} |")
    return [*lines, ""]


def headline(runs: Sequence[SetRun], solvers: Sequence[str]) -> list[str]:
    """One line per set: proven counts and the time ratios of every peer."""
    lines = ["| set | instances | arrange proven, mean / median s | "
             + " | ".join(f"{LABEL[p]}: proven, time / arrange's" for p in solvers[1:]) + " | optima agree |",
             "|---|---:|---|" + "---|" * len(solvers[1:]) + "---|"]
    for run in runs:
        a = stats(run, "arrange")
        assert a is not None
        cells = []
        agree_all, both_all = 0, 0
        for p in solvers[1:]:
            s = stats(run, p)
            if s is None:
                cells.append("-")
                continue
            cells.append(f"{s.proven}/{s.ran}, " + (f"{_ratio(s.ratio)}x" if math.isfinite(s.ratio) else "-"))
            agree_all += s.agree
            both_all += s.both
        ok = "yes" if agree_all == both_all else f"NO ({both_all - agree_all} differ)"
        lines.append(f"| {run.spec.key} | {len(run.rows)} | {a.proven}, {_f(a.mean)} / {_f(a.median)} | "
                     + " | ".join(cells) + f" | {ok} ({both_all} pairs) |")
    return lines


def versions() -> str:
    out = [f"highspy {version('highspy')}"]
    for pkg in ("ortools", "PySCIPOpt"):
        try:
            out.append(f"{pkg} {version(pkg)}")
        except PackageNotFoundError:
            out.append(f"{pkg} not installed")
    try:
        import pyscipopt

        out.append(f"SCIP {pyscipopt.Model().version()}")
    except ImportError:
        pass
    return ", ".join(out)


def document(runs: Sequence[SetRun], solvers: Sequence[str], skipped: Sequence[str], command: str,
             wall: float, pending: Sequence[str] = ()) -> str:
    """The whole of peers.md."""
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    lines = [
        "# Peers side by side: arrange, CP-SAT and SCIP on the same instances",
        "",
        f"Written by `benchmarks/peers.py`: `{command}`, run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} "
        f"on {machine} (shared with other work), {versions()}; {wall / 60:.0f} min in all.",
        "",
        "Each instance is solved by arrange (`solve(problem, SolveParams(method='mip'))`, gaps 0, one thread) and "
        "right after it by each peer: CP-SAT on one circuit over items and placeholders (integer lengths, the "
        "rounding interval proven within 1e-7 of the cost), with 1 and with 2 workers (the machine has 2 cores), "
        "and SCIP on one thread: the study's reference link model with lazy subtour cuts on the study's "
        "single-type sets, and a directed arc model with lazy subtour cuts on the time-frame, chess and packing "
        "sets (the paper's undirected multi-type model is not exact). Gaps 0 everywhere. Every tour's cost is "
        "recomputed by `arrange.solver.check`; \"proven optimal\" is the solver's own verdict, and the optima "
        "agree when they differ by at most 1e-6 of arrange's. Times are wall-clock: arrange's whole `solve` call "
        "(its heuristic start included), a peer's model building plus solve; a run stopped by the time limit "
        "counts at its time in the means. The ratio is the geometric mean over the instances both proved of "
        "the peer's time divided by arrange's; \"incl. stopped runs\" takes every instance the peer ran, with "
        "stopped runs at their time, so it understates the peer's time. arrange and SCIP solve every instance; "
        "CP-SAT solves the first instances of a set only where the table says so (it proves few of the larger "
        "ones within the limit, and each stopped run costs the limit twice). The models are described in the "
        "docstring of `benchmarks/peers.py`.",
        "",
    ]
    if skipped:
        lines += ["Skipped: " + "; ".join(skipped) + ".", ""]
    if pending:
        lines += ["Run in progress: sets " + ", ".join(pending) + " not yet solved.", ""]
    lines += ["## Headline", "", *headline(runs, solvers), "",
              "Cells: instances proven optimal / instances run, and the peer's time divided by arrange's "
              "(geometric mean over the instances both proved).", "", "## Per set", ""]
    for run in runs:
        lines += set_table(run, solvers)
    return "\n".join(lines).rstrip() + "\n"


# --- command line ------------------------------------------------------------------------------------------


def one(argv: Sequence[str]) -> int:
    """`peers.py one PEER FILE [--experiment K] [--time-limit S]`: one solve in this process, JSON printed."""
    ap = argparse.ArgumentParser(prog="peers.py one", description="one solve by a peer, as a fresh process")
    ap.add_argument("peer", choices=PEERS)
    ap.add_argument("file")
    ap.add_argument("--experiment", type=int, default=None)
    ap.add_argument("--time-limit", type=float, default=None)
    a = ap.parse_args(argv)
    why = missing(a.peer)
    if why:
        print(why, file=sys.stderr)
        return 2
    f = Path(a.file)
    problem = load_author_csv(f, a.experiment) if a.experiment is not None else load(f)
    print(json.dumps(run_solver(a.peer, problem, a.time_limit).to_dict()))
    return 0


def _positive(text: str) -> float:
    x = float(text)
    if not (x > 0 and math.isfinite(x)):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return x


def _count(text: str) -> int:
    k = int(text)
    if k < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return k


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["one"]:
        return one(argv[1:])
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    ap.add_argument("--sets", nargs="+", choices=list(SETS), default=list(SETS), help="sets to run (default all)")
    ap.add_argument("--limit", type=_count, default=None, metavar="K", help="only the first K instances of each set")
    ap.add_argument("--time-limit", type=_positive, default=None, metavar="S",
                    help="time limit per instance and solver for every set (default: per set, 30 s; 60 s at "
                         "100 pairs)")
    ap.add_argument("--cpsat-first", type=_count, default=None, metavar="K",
                    help="CP-SAT on the first K instances of every set (default: all, but 6 at 32 pairs and 3 at "
                         "100 and 200 pairs)")
    ap.add_argument("--fresh", type=_count, default=3, metavar="K",
                    help="fresh-process solves of the first K instances of each set (default 3; 0: none)")
    ap.add_argument("--peers", nargs="+", choices=PEERS, default=list(PEERS), help="peers to run (default all)")
    ap.add_argument("--no-write", action="store_true", help="print only, leave benchmarks/peers.md alone")
    ap.add_argument("--out", type=Path, default=OUT, help="the table to write (default benchmarks/peers.md)")
    a = ap.parse_args(argv)
    if a.limit == 0:
        ap.error("--limit: expected at least 1")
    skipped = []
    solvers = ["arrange"]
    for p in a.peers:
        why = missing(p)
        if why:
            print(why, flush=True)
            skipped.append(why)
        else:
            solvers.append(p)
    command = "python benchmarks/peers.py" + ("" if not argv else " " + " ".join(argv))
    t0 = time.perf_counter()
    warm_up(solvers)
    runs = []
    for key in a.sets:
        spec = SETS[key]
        tl = a.time_limit or spec.time_limit
        first = a.cpsat_first if a.cpsat_first is not None else spec.cpsat_first
        print(f"== {key}: {spec.title}; time limit {tl:g} s", flush=True)
        run = solve_set(spec, solvers, a.limit, tl, first)
        run = SetRun(run.spec, run.time_limit, run.cpsat_first, run.rows, fresh_runs(run, solvers, a.fresh),
                     run.wall)
        runs.append(run)
        print("\n".join(set_table(run, solvers)), flush=True)
        if not a.no_write and len(runs) < len(a.sets):  # the sets so far, in case the run is cut short
            write_text_atomic(a.out, document(runs, solvers, skipped, command, time.perf_counter() - t0,
                                              [k for k in a.sets if k not in {r.spec.key for r in runs}]))
    text = document(runs, solvers, skipped, command, time.perf_counter() - t0)
    print(text)
    if not a.no_write:
        write_text_atomic(a.out, text)
    ok = all(r.agrees(p) is not False and not r.undercuts(p) for run in runs for r in run.rows for p in solvers)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
