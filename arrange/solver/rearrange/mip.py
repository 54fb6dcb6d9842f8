"""Exact solve of the event-routing model (`events.EventModel`) with HiGHS: LP cut rounds, reduced-cost fixing
against the incumbent (the fixed arcs leave the HiGHS model), the cuts the root LP holds with slack dropped,
then MIP solves; cuts violated by an integer answer are added and the MIP solved again.

highspy has no working lazy-constraint callback, so order and subtour cuts are found on each answer by max
flow and the model is solved again, restarting from the best tour known. Every tour's cost is recomputed
by `check`; a tour cheaper than the bound HiGHS reports is distrusted (the run is repeated without a start).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import highspy
import numpy as np

from arrange.solver.check import check
from arrange.solver.control import SolveControl
from arrange.solver.highs import MS, interrupt_at, new_highs, time_left
from arrange.solver.rearrange.events import EventModel
from arrange.solver.rearrange.flowcuts import separate_flows
from arrange.solver.types import SolveParams, Tour
from arrange.solver.unique import sorted_unique

TOL = 1e-9
# HiGHS's cut pool keeps up to 10 000 rows by default; at the root of a 32-piece board it separates some 6 000
# cuts of its own on a model of 600 columns, and with this smaller pool its node LPs stay lighter (the proven
# chess rearrangements about 15 % faster side by side, none lost)
POOL_SOFT_LIMIT = 1000


def closes(cost: float, bound: float, rel_gap: float) -> bool:
    """A bound this close to a plan's cost proves the plan (within `rel_gap`, and float round-off)."""
    return cost - bound <= max(1e-9, rel_gap * abs(cost)) + 1e-9 * max(1.0, cost)


@dataclass
class EventResult:
    """What the solve loop produced: the best tour (None: none found), its model cost and the bound."""

    tour: Tour | None
    cost: float
    bound: float
    proven: bool
    infeasible: bool = False
    message: str = ""
    stats: dict[str, float] = field(default_factory=dict)
    cleared: bool = False  # stopped at the cutoff: no plan of the model is cheaper than the one known outside it


CLEARED = "no plan of this model is cheaper than the plan known (its bound reached that plan's cost)"


class _Solver:
    """One HiGHS instance holding the model's columns, base rows and the cuts added so far."""

    def __init__(self, model: EventModel, params: SolveParams, extra_rows: list[tuple[list[int], list[float],
                 float, float]] | None = None, mtz: bool = False) -> None:
        self.model = model
        h = new_highs(params)
        h.setOptionValue("mip_pool_soft_limit", POOL_SOFT_LIMIT)
        na, nv = model.n_arcs, model.n_vis
        lo = np.concatenate([np.zeros(na), model.vis_lower])
        hi = np.concatenate([np.ones(na), model.vis_upper])
        cost = np.concatenate([model.cost, np.zeros(nv)])
        h.addCols(na + nv, cost, lo, hi, 0, np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int32), np.zeros(0))
        self.h = h
        self.n_cols = na + nv
        self.cuts = 0
        self.pos: np.ndarray | None = None  # after `drop_arcs`: each column's index in h, -1 when dropped
        idx, val, rlo, rhi = model.rows
        self._add(idx, val, rlo, rhi)
        if extra_rows:
            self._add([r[0] for r in extra_rows], [r[1] for r in extra_rows],
                      np.array([r[2] for r in extra_rows]), np.array([r[3] for r in extra_rows]))
        self.mtz = mtz
        if mtz:
            nn = model.n_nodes
            ulo = np.zeros(nn)
            uhi = np.full(nn, float(nn))
            uhi[model.O] = 0.0
            h.addCols(nn, np.zeros(nn), ulo, uhi, 0, np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int32),
                      np.zeros(0))
            oi, ov, olo, ohi = model.order_rows(self.n_cols)
            self.mtz_rows = h.getNumRow()  # the first of the arcs' position rows, one per arc in arc order
            self._add(oi, ov, olo, ohi)
        self.first_cut_row = h.getNumRow()

    def purge_slack(self, tol: float = 1e-6) -> int:
        """Delete the cut rows that the current LP answer holds with slack; returns how many. Subtour and order
        cuts each cross hundreds of arcs (a million nonzeros on a 32-piece board after 60 rounds) and only the
        tight ones make the bound; the model stays complete without them (the position rows)."""
        h = self.h
        n = h.getNumRow()
        act = np.asarray(h.getSolution().row_value)
        if n <= self.first_cut_row or len(act) != n:
            return 0
        lp = h.getLp()
        lo = np.asarray(lp.row_lower_)[self.first_cut_row:]
        hi = np.asarray(lp.row_upper_)[self.first_cut_row:]
        act = act[self.first_cut_row:]
        slack = np.minimum(np.where(lo > -highspy.kHighsInf, act - lo, np.inf),
                           np.where(hi < highspy.kHighsInf, hi - act, np.inf))
        rows = (self.first_cut_row + np.flatnonzero(slack > tol)).astype(np.int32)
        if len(rows):
            h.deleteRows(len(rows), rows)
        return len(rows)

    def _add(self, idx: list[list[int]], val: list[list[float]], lo: np.ndarray, hi: np.ndarray) -> None:
        if not idx:
            return
        flat_i = np.asarray([c for r in idx for c in r], dtype=np.int64)
        flat_v = np.asarray([v for r in val for v in r], dtype=float)
        lengths = np.asarray([len(r) for r in idx], dtype=np.int64)
        if self.pos is not None:  # dropped arcs are fixed at 0: leave them out of the row
            flat_i = self.pos[flat_i]
            keep = flat_i >= 0
            row_of = np.repeat(np.arange(len(idx)), lengths)
            lengths = np.bincount(row_of[keep], minlength=len(idx))
            flat_i, flat_v = flat_i[keep], flat_v[keep]
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int32)
        flat_i = flat_i.astype(np.int32)
        inf = highspy.kHighsInf
        lo = np.where(np.isfinite(lo), lo, -inf)
        hi = np.where(np.isfinite(hi), hi, inf)
        self.h.addRows(len(idx), lo, hi, len(flat_i), starts, flat_i, flat_v)

    def drop_arcs(self, arcs: np.ndarray) -> None:
        """Delete these arc columns (fixed at 0 for good) and their position rows from h: smaller rows, faster
        node LPs. Once per instance; rows added later leave the deleted arcs out."""
        assert self.pos is None, "drop_arcs runs once"
        arcs = sorted_unique(arcs)
        if not len(arcs):
            return
        self.h.deleteCols(len(arcs), arcs.astype(np.int32))
        if self.mtz:  # an arc's position row holds nothing once the arc is gone
            rows = (self.mtz_rows + arcs).astype(np.int32)
            self.h.deleteRows(len(rows), rows)
        alive = np.ones(self.h.getNumCol() + len(arcs), dtype=bool)
        alive[arcs] = False
        self.pos = np.where(alive, np.cumsum(alive) - 1, -1)

    def values(self) -> np.ndarray:
        """The current solution over the model's columns (arcs, visits; dropped arcs 0)."""
        got = np.asarray(self.h.getSolution().col_value)
        if self.pos is None:
            return got[: self.n_cols]
        out = np.zeros(self.n_cols)
        ix = self.pos[: self.n_cols]
        out[ix >= 0] = got[ix[ix >= 0]]
        return out

    def model_cols_kept(self) -> int:
        """How many of the model's columns (arcs, visits) h still holds."""
        return self.n_cols if self.pos is None else int((self.pos[: self.n_cols] >= 0).sum())

    def columns(self, full: np.ndarray) -> np.ndarray:
        """A vector over every column ever added (model columns, then positions) as h holds them now."""
        return full if self.pos is None else full[self.pos >= 0]

    def add_cuts(self, cuts: list) -> None:
        rows = [self.model.cut_coefficients(c) for c in cuts]
        self._add([r[0] for r in rows], [r[1] for r in rows], np.array([r[2] for r in rows]),
                  np.array([r[3] for r in rows]))
        self.cuts += len(rows)


def _lp_cuts(model: EventModel, x: np.ndarray) -> list:
    """The next round's cuts on an LP answer: subtour and order cuts, else conflict rows, else two-path cuts."""
    return model.separate(x) or model.separate_conflicts(x) or separate_flows(model, x)


def solve_events(model: EventModel, params: SolveParams, incumbent: Tour | None, deadline: float | None,
                 extra_rows: list[tuple[list[int], list[float], float, float]] | None = None,
                 max_lp_rounds: int = 60, max_mip_rounds: int = 200, mtz: bool = True,
                 max_nodes: int | None = None, cutoff: float = math.inf, control: SolveControl | None = None,
                 stage: str = "", cap: float = math.inf) -> EventResult:
    """Solve the model to proven optimality, or until `deadline` (a `time.perf_counter()` value) or until
    HiGHS has searched `max_nodes` branch-and-bound nodes over all its runs (a limit of work, not of time).
    `cutoff`: the cost of a plan known outside the model; once the bound reaches it the solve stops, since no
    plan of the model is cheaper (`EventResult.cleared`). `control`: a stop request ends the solve like the
    deadline; progress of `stage` is reported with bounds of at most `cap` (the bound of the plans outside
    the model, so that the bound reported holds for the whole problem)."""
    s = _Solver(model, params, extra_rows, mtz)
    unwatch = interrupt_at(s.h, deadline, control, f"{stage}: branch and bound", cap)
    try:
        return _solve_events(model, params, incumbent, deadline, s, max_lp_rounds, max_mip_rounds, max_nodes,
                             cutoff, _Report(control, stage, cap))
    finally:
        unwatch()


@dataclass(frozen=True)
class _Report:
    """Progress of one model's solve: the stage's name and the cap on its bounds (see `solve_events`)."""

    control: SolveControl | None
    stage: str
    cap: float

    def __call__(self, what: str, incumbent: float, bound: float) -> None:
        if self.control is not None:
            self.control.update(f"{self.stage}: {what}", incumbent if math.isfinite(incumbent) else None,
                                min(bound, self.cap) if math.isfinite(bound) else None)


def _solve_events(model: EventModel, params: SolveParams, incumbent: Tour | None, deadline: float | None,
                  s: _Solver, max_lp_rounds: int, max_mip_rounds: int, max_nodes: int | None,
                  cutoff: float, report: _Report) -> EventResult:
    problem = model.layout.problem
    stats = {"arcs": float(model.n_arcs), "nodes": float(model.n_nodes), "cuts": 0.0, "lp_rounds": 0.0,
             "mip_solves": 0.0, "mip_nodes": 0.0}
    h = s.h
    best_tour: Tour | None = None
    best_x: np.ndarray | None = None
    best_cost = math.inf

    def model_cost(x: np.ndarray) -> float:
        return float(model.cost @ x[: model.n_arcs])

    if incumbent is not None:
        x0 = model.tour_to_x(incumbent)
        if x0 is not None and not model.separate(x0):
            best_tour, best_x, best_cost = incumbent, x0, model_cost(x0)
    bound = -math.inf
    lp_value = -math.inf
    t0 = time.perf_counter()
    pending = False  # cuts added since the last LP solve
    for _ in range(max_lp_rounds):
        if not time_left(h, deadline, control=report.control):
            break
        h.run()
        pending = False
        st = h.getModelStatus()
        if st == MS.kInfeasible:
            stats["lp_rounds"] += 1
            stats["cuts"] = float(s.cuts)
            return EventResult(None, math.inf, math.inf, False, infeasible=True,
                               message="no plan in the model (each item moves at most twice)", stats=stats)
        if st != MS.kOptimal:
            break
        stats["lp_rounds"] += 1
        x_lp = s.values()
        lp_value = float(h.getInfo().objective_function_value)
        bound = max(bound, lp_value)
        report(f"LP round {int(stats['lp_rounds'])}", best_cost, bound)
        if (math.isfinite(cutoff) and closes(cutoff, bound, params.rel_gap)
                and not (best_x is not None and best_cost < cutoff)):
            stats["lp_seconds"] = time.perf_counter() - t0
            stats["cuts"] = float(s.cuts)
            return EventResult(best_tour, best_cost, bound, best_x is not None and closes(best_cost, bound,
                               params.rel_gap), message=CLEARED, stats=stats, cleared=True)
        cuts = _lp_cuts(model, x_lp)
        if not cuts:
            break
        s.add_cuts(cuts)
        pending = True
    if pending and time_left(h, deadline, control=report.control):
        # the round limit ended the loop with that round's cuts added: solve once more, so that the reduced
        # costs and the tight rows below are those of the LP with every cut
        h.run()
        if h.getModelStatus() == MS.kOptimal:
            lp_value = float(h.getInfo().objective_function_value)
            bound = max(bound, lp_value)
    stats["lp_seconds"] = time.perf_counter() - t0
    stats["root_bound"] = bound
    if h.getModelStatus() == MS.kOptimal and stats["lp_rounds"] > 0:
        off = np.zeros(0, dtype=np.int64)
        if best_x is not None:
            rc = np.asarray(h.getSolution().col_dual)[: model.n_arcs]
            off = np.flatnonzero(rc > (best_cost - lp_value) + 1e-7 * max(1.0, abs(best_cost)))
            off = off[best_x[off] < 0.5]
            stats["fixed_arcs"] = float(len(off))
        stats["purged_cuts"] = float(s.purge_slack())
        if len(off):
            s.drop_arcs(off)
    n_int = s.model_cols_kept()  # the arcs left and the visits, the first columns of h
    h.changeColsIntegrality(n_int, np.arange(n_int, dtype=np.int32), np.full(n_int, highspy.HighsVarType.kInteger))
    message = ""
    use_start = True
    for _ in range(max_mip_rounds):
        if not time_left(h, deadline, control=report.control):
            message = "time limit reached"
            break
        if max_nodes is not None:
            left = max_nodes - int(stats["mip_nodes"])
            if left <= 0:
                message = "node limit reached"
                break
            h.setOptionValue("mip_max_nodes", left)
        if best_x is not None and use_start:
            sol = highspy.HighsSolution()
            full = best_x
            if s.mtz:
                u = np.zeros(model.n_nodes)
                path = model.route(best_x)
                if path is not None:
                    u[np.asarray(path)] = np.arange(len(path), dtype=float)
                full = np.concatenate([best_x, u])
            sol.col_value = s.columns(full).tolist()
            sol.value_valid = True
            h.setSolution(sol)
        h.run()
        stats["mip_solves"] += 1
        st = h.getModelStatus()
        info = h.getInfo()
        stats["mip_nodes"] += float(info.mip_node_count)
        if st == MS.kInfeasible:
            if best_x is None:
                stats["cuts"] = float(s.cuts)
                return EventResult(None, math.inf, math.inf, False, infeasible=True,
                                   message="no plan in the model (each item moves at most twice)", stats=stats)
            message = "the model became infeasible with a known tour"
            break
        run_bound = float(info.mip_dual_bound) if math.isfinite(info.mip_dual_bound) else -math.inf
        x: np.ndarray | None = None
        if info.primal_solution_status == 2:
            x = np.round(s.values())
            found: list = model.separate(x) or model.separate_conflicts(x)
            if found:
                s.add_cuts(found)
                x = None
            else:
                path = model.route(x)
                if path is None:  # pragma: no cover - separation finds every subtour
                    message = "an integer answer that is not one route"
                    break
                tour = model.path_to_tour(path)
                c = model_cost(x)
                if c < best_cost - TOL:
                    best_tour, best_x, best_cost = tour, x, c
                    report("branch and bound", best_cost, bound)
        if st == MS.kOptimal and x is not None:
            if best_cost < run_bound - 1e-7 * max(1.0, abs(run_bound)):
                use_start = False  # a tour cheaper than the run's own bound: distrust the run, solve again
                continue
            bound = max(bound, run_bound)
            if not closes(best_cost, bound, params.rel_gap):
                message = "stopped at the requested relative gap"
            break
        if st == MS.kOptimal:
            bound = max(bound, run_bound)
            continue
        if st in (MS.kTimeLimit, MS.kInterrupt, MS.kSolutionLimit):
            bound = max(bound, run_bound)
            message = "node limit reached" if st == MS.kSolutionLimit else "time limit reached"
            break
        message = f"HiGHS stopped with status {h.modelStatusToString(st)}"
        break
    else:
        message = f"no order-feasible route after {max_mip_rounds} cut rounds"
    stats["cuts"] = float(s.cuts)
    proven = False
    if best_tour is not None:
        bound = min(bound, best_cost)
        verdict = check(problem, best_tour)
        stats["check_cost"] = verdict.cost
        # proven by the bound, also when a limit stopped the search just as the bound reached the plan
        proven = closes(best_cost, bound, params.rel_gap)
        if proven:
            message = ""
    return EventResult(best_tour, best_cost, bound, proven, message=message, stats=stats)


def root_bound(model: EventModel, params: SolveParams, deadline: float | None, max_rounds: int = 60,
               extra_rows: list[tuple[list[int], list[float], float, float]] | None = None,
               enough: float = math.inf, control: SolveControl | None = None,
               stage: str = "") -> tuple[float, dict[str, float]]:
    """The LP bound of the model (with `extra_rows`) after cut rounds, within `deadline`, stopping once it
    reaches `enough` or at a stop request through `control` (which sees the rounds as `stage`, without their
    bound: the rows may leave plans out); -inf when no LP round finished, inf when the LP is infeasible."""
    s = _Solver(model, params, extra_rows, mtz=False)
    h = s.h
    unwatch = interrupt_at(h, None, control) if control is not None else None
    try:
        return _root_rounds(model, s, deadline, max_rounds, enough, control, stage)
    finally:
        if unwatch is not None:
            unwatch()


def _root_rounds(model: EventModel, s: _Solver, deadline: float | None, max_rounds: int, enough: float,
                 control: SolveControl | None, stage: str) -> tuple[float, dict[str, float]]:
    h = s.h
    bound = -math.inf
    rounds = 0
    for _ in range(max_rounds):
        if not time_left(h, deadline, control=control):
            break
        if control is not None:
            control.update(f"{stage}: LP round {rounds + 1}")
        h.run()
        if h.getModelStatus() == MS.kInfeasible:
            return math.inf, {"lp_rounds": float(rounds + 1)}
        if h.getModelStatus() != MS.kOptimal:
            break
        rounds += 1
        x = np.asarray(h.getSolution().col_value)[: s.n_cols]
        bound = max(bound, float(h.getInfo().objective_function_value))
        if bound >= enough:
            break
        cuts = _lp_cuts(model, x)
        if not cuts:
            break
        s.add_cuts(cuts)
    return bound, {"lp_rounds": float(rounds), "cuts": float(s.cuts)}
