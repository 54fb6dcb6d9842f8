"""HiGHS in one place: a quiet instance with the solver's settings, the time-left rule, rows in bulk, and the
bound of exact duals that every LP bound of the solver rests on (`lagrangian`, over an LP kept in a
`ColumnMatrix`)."""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import highspy
import numpy as np

from arrange.solver.control import SolveControl, stopped, subscribe
from arrange.solver.linalg import segment_dot
from arrange.solver.params import SolveParams

MS = highspy.HighsModelStatus
INF = highspy.kHighsInf


class Highs(highspy.Highs):
    """highspy's Highs whose `run` raises what a callback subscribed through `control.subscribe` raised during it
    (HiGHS itself would swallow it and return an error status)."""

    callback_error: BaseException | None = None

    def run(self) -> highspy.HighsStatus:
        status = super().run()
        error, self.callback_error = self.callback_error, None
        if error is not None:
            raise error
        return status


def new_highs(params: SolveParams | None = None) -> highspy.Highs:
    """A Highs instance with the solver's settings (see `configure`); its one-time banner goes to /dev/null,
    not into a caller's stdout (e.g. JSON)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            h = Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    configure(h, params or SolveParams())
    return h


def configure(h: highspy.Highs, params: SolveParams) -> None:
    """Output, threads, seed and gaps from `params`; presolve off: it costs more than it saves once cut rounds
    have tightened a model, and with a starting solution it once produced a wrong "optimal" answer. No analytic
    centre at a MIP's root: HiGHS computes it by an interior-point solve that neither its time limit nor an
    interrupt stops (55 s past a 10 s limit on a 32-piece rearrangement's full model, 1.45 M nonzeros)."""
    h.setOptionValue("output_flag", bool(params.verbose))
    h.setOptionValue("threads", int(params.threads))
    h.setOptionValue("random_seed", int(params.seed))
    h.setOptionValue("mip_rel_gap", float(params.rel_gap))
    h.setOptionValue("mip_abs_gap", 0.0 if params.rel_gap == 0.0 else 1e-6)
    h.setOptionValue("presolve", "off")
    h.setOptionValue("mip_find_analytic_centre", False)


def time_left(h: highspy.Highs, deadline: float | None, reserve: float = 0.0,
              control: SolveControl | None = None) -> bool:
    """Give `h` the wall time left before `deadline` (a `time.perf_counter()` value) less `reserve`;
    False when none is left or a stop was requested through `control`. HiGHS counts its time limit over all
    runs of one instance, so the limit set is its run time so far plus what is left."""
    if stopped(control):
        return False
    if deadline is None:
        return True
    left = deadline - time.perf_counter() - reserve
    if left <= 0:
        return False
    h.setOptionValue("time_limit", h.getRunTime() + max(left, 1e-3))
    return True


def interrupt_at(h: highspy.Highs, deadline: float | None, control: SolveControl | None = None, stage: str = "",
                 cap: float = math.inf) -> Callable[[], None]:
    """Make `h` stop at `deadline` from inside its MIP and simplex loops too: HiGHS checks its own time limit only
    between phases, and one round of its root cuts on a large model can outlast the limit by many seconds.
    With `control`: also stop when a stop is requested, and pass the MIP's dual bound on as progress of
    `stage`, at most `cap` (the bound of the plans that lie outside this model). Returns the function that
    unsubscribes."""

    def stop_now() -> bool:
        return (deadline is not None and time.perf_counter() > deadline) or stopped(control)

    def on_simplex(e: Any) -> None:
        e.interrupt(stop_now())

    def on_mip(e: Any) -> None:
        e.interrupt(stop_now())
        if control is not None and control.due():
            dual = float(e.data_out.mip_dual_bound)
            control.update(stage, bound=min(dual, cap) if math.isfinite(dual) else None)

    off = [subscribe([h.cbSimplexInterrupt], on_simplex), subscribe([h.cbMipInterrupt], on_mip)]

    def unsubscribe() -> None:
        for f in off:
            f()

    return unsubscribe


def add_rows(h: highspy.Highs, lower: np.ndarray, upper: np.ndarray, starts: np.ndarray, index: np.ndarray,
             value: np.ndarray) -> None:
    """Rows lower <= A x <= upper given in CSR form (nothing when there are none)."""
    if len(lower):
        h.addRows(len(lower), lower, upper, len(index), starts.astype(np.int32), index.astype(np.int32), value)


def lagrangian(col_cost: np.ndarray, col_start: np.ndarray, col_row: np.ndarray, col_value: np.ndarray,
               row_lower: np.ndarray, row_upper: np.ndarray, y: np.ndarray, lower: np.ndarray,
               upper: np.ndarray) -> tuple[float, np.ndarray]:
    """A lower bound on min c x over lower <= x <= upper and the rows, from the row duals `y` alone, and the
    reduced costs it rests on: duals of the wrong sign for their row are clipped to 0, the reduced costs
    c - A^T y recomputed (summed in row order within each column, so the value does not depend on how a
    library blocks the sum) and each column put at its cheaper bound. Valid for any duals, so unlike an LP
    solver's objective it does not inherit the solver's tolerances. The matrix is given column-wise."""
    y = np.where((y > 0) & ~np.isfinite(row_lower), 0.0, y)
    y = np.where((y < 0) & ~np.isfinite(row_upper), 0.0, y)
    value = float(np.where(y > 0, y * np.where(np.isfinite(row_lower), row_lower, 0.0),
                           y * np.where(np.isfinite(row_upper), row_upper, 0.0)).sum())
    aty = np.empty(len(col_cost))
    segment_dot(col_start.astype(np.int64), col_row.astype(np.int64), col_value.astype(float),
                np.ascontiguousarray(y, dtype=float), aty)
    rc = col_cost - aty
    at = np.where(rc > 0, lower, np.where(rc < 0, upper, 0.0))
    if not np.all(np.isfinite(at[rc != 0])):
        return -math.inf, rc  # a column with an infinite bound on its cheaper side: no finite bound from these duals
    return value + float((rc * np.where(rc != 0, at, 0.0)).sum()), rc


class ColumnMatrix:
    """An LP's costs, row bounds and matrix as they grow, kept for `lagrangian`: entries are appended as
    (row, column, value) and sorted column-wise (rows ascending) when a bound is asked for."""

    def __init__(self) -> None:
        self.cost = np.zeros(0)
        self.row_lower = np.zeros(0)
        self.row_upper = np.zeros(0)
        self._entries: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._csc: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def add(self, cost: np.ndarray | None = None, lower: np.ndarray | None = None, upper: np.ndarray | None = None,
            rows: np.ndarray | None = None, cols: np.ndarray | None = None, values: np.ndarray | None = None) -> None:
        """Append columns of `cost`, rows with bounds lower..upper, and entries (rows, cols, values) in the
        numbering after the appending."""
        if cost is not None:
            self.cost = np.concatenate([self.cost, cost])
        if lower is not None and upper is not None:
            self.row_lower = np.concatenate([self.row_lower, lower])
            self.row_upper = np.concatenate([self.row_upper, upper])
        if rows is not None and cols is not None and len(rows):
            vals = np.ones(len(rows)) if values is None else np.asarray(values, dtype=float)
            self._entries.append((np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64), vals))
        self._csc = None

    def bound(self, y: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[float, np.ndarray]:
        """`lagrangian` of this LP under row duals `y` (rows added after them count with dual 0)."""
        if len(y) < len(self.row_lower):
            y = np.concatenate([y, np.zeros(len(self.row_lower) - len(y))])
        if self._csc is None:
            if self._entries:
                rows = np.concatenate([e[0] for e in self._entries])
                cols = np.concatenate([e[1] for e in self._entries])
                vals = np.concatenate([e[2] for e in self._entries])
            else:
                rows = cols = np.zeros(0, dtype=np.int64)
                vals = np.zeros(0)
            order = np.lexsort((rows, cols))
            self._entries = [(rows[order], cols[order], vals[order])]
            self._csc = (np.searchsorted(cols[order], np.arange(len(self.cost) + 1)), rows[order], vals[order])
        starts, rows, vals = self._csc
        return lagrangian(self.cost, starts, rows, vals, self.row_lower, self.row_upper, y, lower, upper)
