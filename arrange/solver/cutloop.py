"""The LP cut-and-price loop that every LP bound and every root of the exact models runs.

Solve the LP; separate violated subtour cuts on its answer; every `price_every` rounds, or whenever no cut is
found, price the duals: the Lagrangian bound of the duals (a valid lower bound whatever the duals are) and, for
a model with columns left out, the columns of negative reduced cost to add. The loop ends when a round adds
neither cuts nor columns (the LP is solved to the end, `complete`), at the deadline, at a stop request, or after
`max_rounds`; a bound is known at every end, from the last optimal duals.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from arrange.solver.control import STOPPED, SolveControl, stopped
from arrange.solver.highs import MS, time_left


@dataclass(frozen=True)
class LoopOutcome:
    """How a cut loop ended: its rounds, cuts and columns added, the best bound of the duals priced, whether
    the LP was solved to the end, why it stopped otherwise, and the row duals of its last optimal LP answer."""

    rounds: int
    cuts: int
    priced: int
    bound: float
    complete: bool
    message: str
    dual: np.ndarray | None


def cut_and_price(
    h: Any,
    separate: Callable[[], list[np.ndarray]],
    add_cuts: Callable[[list[np.ndarray]], None],
    price: Callable[[np.ndarray, bool], tuple[float, int]],
    *,
    max_rounds: int,
    deadline: float | None = None,
    control: SolveControl | None = None,
    stage: str = "LP",
    incumbent: float | None = None,
    price_every: int | None = None,
    reserve: Callable[[], float] | None = None,
    escalate: Callable[[], bool] | None = None,
    bound: float = -math.inf,
) -> LoopOutcome:
    """Run the loop on the HiGHS model `h`.

    separate(): violated cuts on the current LP answer; add_cuts(sets) adds them; price(dual, add) returns the
    Lagrangian bound of the row duals `dual` and, with `add`, adds the columns of negative reduced cost and
    says how many. price_every: rounds between pricings while cuts are found (None: only when none is found).
    reserve(): seconds kept free before the deadline (one more pricing); escalate(): called when a round adds
    nothing, True when it switched to a stronger separation (the loop goes on). incumbent, stage: for the
    progress reports through `control`; bound: the best bound known before the loop."""
    rounds = cuts = priced = since = 0
    complete = priced_now = False
    message = ""
    dual: np.ndarray | None = None
    for _ in range(max_rounds):
        if not time_left(h, deadline, reserve() if reserve is not None else 0.0, control):
            message = STOPPED if stopped(control) else "stopped at the time limit"
            break
        h.run()
        status = h.getModelStatus()
        if status != MS.kOptimal:
            message = f"LP stopped: {h.modelStatusToString(status)}"
            break
        rounds += 1
        if control is not None:
            control.update(f"{stage}, round {rounds}", incumbent, bound if math.isfinite(bound) else None)
        since += 1
        priced_now = False
        dual = np.asarray(h.getSolution().row_dual, dtype=float)
        sets = separate()
        if sets and (price_every is None or since < price_every):
            add_cuts(sets)
            cuts += len(sets)
            continue
        value, added = price(dual, True)
        since, priced_now = 0, True
        bound = max(bound, value)
        priced += added
        if sets:
            add_cuts(sets)
            cuts += len(sets)
            continue
        if added or (escalate is not None and escalate()):
            continue
        complete = True
        break
    else:
        message = f"stopped after {max_rounds} LP rounds"
    if not priced_now and dual is not None:
        bound = max(bound, price(dual, False)[0])  # the duals of the last optimal LP answer
    return LoopOutcome(rounds, cuts, priced, bound, complete, message, dual)
