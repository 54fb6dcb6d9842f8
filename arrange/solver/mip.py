"""Exact solve of the arc model (types, spares, sections) with HiGHS LPs and the shared branch and cut.

The root: the LP relaxation over all arcs, tightened by the cut loop (`cutloop`; support components, then
exact min cuts), its bound from exact duals (`highs.lagrangian`); then the branch and cut of `branch` from the
best tour known, every arc whose root reduced cost exceeds the gap ruled out. Every bound the answer carries
is the Lagrangian bound of some dual answer, as on the link model, never a solver's reported objective.
"""

from __future__ import annotations

import math

import numpy as np

from arrange.problem import Problem
from arrange.solver.branch import branch_and_cut
from arrange.solver.check import check
from arrange.solver.control import STOPPED, SolveControl, stopped
from arrange.solver.cutloop import cut_and_price
from arrange.solver.greedy import greedy_tour
from arrange.solver.highs import INF, MS, ColumnMatrix, add_rows, new_highs, time_left
from arrange.solver.model import ArcModel, make_rows, simple_bound
from arrange.solver.params import SolveParams
from arrange.solver.stats import ArcStats, BranchStats
from arrange.solver.types import ExactResult, Tour

__all__ = ["ArcLP", "solve_arc_model"]

EPS_REL = 1e-10  # a bound within this share of the incumbent proves it


class ArcLP:
    """The arc model's LP in HiGHS, every arc a column, with its base rows and the subtour cuts added so far."""

    def __init__(self, model: ArcModel, params: SolveParams) -> None:
        self.model = model
        na = model.n_arcs
        self.h = new_highs(params)
        self.h.addCols(na, model.cost, np.zeros(na), np.ones(na), 0, np.zeros(na, dtype=np.int32),
                       np.zeros(0, dtype=np.int32), np.zeros(0))
        self.cols = self.pos = np.arange(na)
        self.matrix = ColumnMatrix()
        self.matrix.add(cost=model.cost)
        self.cuts = 0
        self._add(model.rows.lower, model.rows.upper, model.rows.starts, model.rows.index, model.rows.value)

    def _add(self, lower: np.ndarray, upper: np.ndarray, starts: np.ndarray, index: np.ndarray,
             value: np.ndarray) -> None:
        first = len(self.matrix.row_lower)
        lengths = np.diff(np.append(starts, len(index)))
        self.matrix.add(lower=lower, upper=upper, rows=first + np.repeat(np.arange(len(lower)), lengths), cols=index,
                        values=value)
        add_rows(self.h, lower, upper, starts, index, value)

    def add_cuts(self, sets: list[np.ndarray]) -> None:
        """Add the subtour cuts x(in(S)) >= 1 of the node sets `sets`."""
        if not sets:
            return
        rows = make_rows([self.model.cut_row(s) for s in sets])
        self._add(rows.lower, np.full(rows.count, INF), rows.starts, rows.index, rows.value)
        self.cuts += len(sets)

    def x(self) -> np.ndarray:
        return np.asarray(self.h.getSolution().col_value)

    def duals(self) -> np.ndarray:
        return np.asarray(self.h.getSolution().row_dual, dtype=float)

    def lagrangian(self, lo: np.ndarray, hi: np.ndarray) -> tuple[float, np.ndarray]:
        """The bound of the current row duals over the column bounds lo..hi, and its reduced costs."""
        return self.matrix.bound(self.duals(), lo, hi)

    def separate(self, x: np.ndarray, integral: bool) -> list[np.ndarray]:
        return self.model.separate(x, mincut=not integral)

    def tour(self, x: np.ndarray) -> Tour | None:
        return self.model.x_to_tour(x)

    def rebuilt(self, keep: np.ndarray) -> None:
        """Not rebuilt: every arc stays a column (the models are small)."""
        return None


def solve_arc_model(problem: Problem, params: SolveParams, incumbent: Tour | None, deadline: float | None,
                    control: SolveControl | None = None) -> ExactResult:
    """Solve to proven optimality (or until `deadline`, a `time.perf_counter()` value, or a stop requested
    through `control`)."""
    model = ArcModel(problem)
    lp = ArcLP(model, params)
    na = model.n_arcs
    zeros, ones = np.zeros(na), np.ones(na)
    best_tour = incumbent if incumbent is not None else greedy_tour(problem)
    best_cost = check(problem, best_tour).cost

    def price(dual: np.ndarray, add: bool) -> tuple[float, int]:
        return lp.matrix.bound(dual, zeros, ones)[0], 0

    unwatch = control.watch(lp.h, "arc model LP", mip=False) if control is not None else None
    loop = cut_and_price(lp.h, lambda: model.separate(lp.x()), lp.add_cuts, price, max_rounds=params.arcs.max_lp_rounds,
                         deadline=deadline, control=control, stage="arc model LP", incumbent=best_cost, price_every=1,
                         bound=simple_bound(problem))
    if unwatch is not None:
        unwatch()
    bound = loop.bound

    def stats(fixed: int = 0, branch: BranchStats | None = None) -> ArcStats:
        return ArcStats(na, loop.cuts, loop.rounds, fixed, 0, branch)

    if stopped(control):
        return ExactResult(best_tour, best_cost, min(bound, best_cost), False, STOPPED, stats())
    if bound >= best_cost - EPS_REL * max(1.0, best_cost):
        return ExactResult(best_tour, best_cost, best_cost, True, "", stats())
    if bound >= best_cost * (1.0 - params.rel_gap):
        return ExactResult(best_tour, best_cost, bound, False, "stopped at the requested relative gap", stats())
    if not loop.complete and loop.cuts and time_left(lp.h, deadline, control=control):
        lp.h.run()  # the duals must belong to the rows as they are now
    if lp.h.getModelStatus() == MS.kInfeasible:
        return ExactResult(None, math.inf, math.inf, False, "the model is infeasible", stats())
    if lp.h.getModelStatus() != MS.kOptimal:
        return ExactResult(best_tour, best_cost, min(bound, best_cost), False, "time limit reached", stats())
    # reduced-cost fixing needs the bound and the reduced costs of one and the same dual answer
    root_value, rc = lp.lagrangian(zeros, ones)
    bound = max(bound, root_value)
    fixed = int(np.count_nonzero(root_value + np.maximum(rc, 0.0) > best_cost + 1e-9))
    bp = params.branch
    strong = bp.strong_candidates if bp.strong_candidates is not None else 4
    res = branch_and_cut(lp, na, problem, best_tour, best_cost, root_value, rc, float(params.rel_gap), deadline,
                         bp, strong, control)
    return ExactResult(res.tour, res.cost, max(res.bound, min(bound, res.cost)) if not res.proven else res.bound,
                       res.proven, res.message, stats(fixed, res.stats))
