"""The solver's boundary types: a tour and the outcome of a solve (its parameters are in `params`)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal

from arrange.solver.params import METHODS, SolveParams
from arrange.solver.stats import SolveStats

Status = Literal["optimal", "feasible", "infeasible", "error"]
__all__ = ["METHODS", "ExactResult", "Move", "Solution", "SolveParams", "SolverError", "Status", "Tour", "as_tour"]


@dataclass(frozen=True)
class Move:
    """One pick-and-place: carry item `item` into placeholder `placeholder`."""

    item: int
    placeholder: int


Tour = tuple[Move, ...]


def buffer_passes(tour: Tour) -> int:
    """How many moves of `tour` are an item's earlier moves (to a buffer, or on from one): moves less items."""
    return len(tour) - len({m.item for m in tour})


def as_tour(pairs: Any) -> Tour:
    """A tour from `[[item, placeholder], ...]` or a sequence of `Move`."""
    out = []
    for k, m in enumerate(pairs):
        if isinstance(m, Move):
            out.append(m)
            continue
        try:
            i, p = m
        except (TypeError, ValueError):
            raise ValueError(f"tour[{k}]: expected [item, placeholder], got {m!r}") from None
        if isinstance(i, bool) or isinstance(p, bool) or not (float(i).is_integer() and float(p).is_integer()):
            raise ValueError(f"tour[{k}]: indices must be integers, got {m!r}")
        out.append(Move(int(i), int(p)))
    return tuple(out)


@dataclass(frozen=True)
class Solution:
    """What a solve found. `cost` is always recomputed by `check` from the problem."""

    status: Status
    tour: Tour
    cost: float
    bound: float
    seconds: float
    method: str
    message: str = ""
    stats: SolveStats | None = field(default=None, compare=False)

    @property
    def gap(self) -> float:
        """Relative gap (cost - bound) / cost; 0 when proven optimal, inf without a tour (an empty tour of a
        rearrangement, every item left where it stands, is a tour)."""
        if not math.isfinite(self.cost):
            return math.inf
        if self.status == "optimal":
            return 0.0
        if not math.isfinite(self.bound):
            return math.inf
        return max(0.0, (self.cost - self.bound) / max(abs(self.cost), 1e-12))

    def to_dict(self) -> dict[str, Any]:
        """The JSON answer (docs/format.md)."""
        def num(x: float) -> float | None:
            return round(x, 9) if math.isfinite(x) else None

        d: dict[str, Any] = {
            "status": self.status,
            "cost": num(self.cost),
            "bound": num(self.bound),
            "gap": num(self.gap),
            "seconds": round(self.seconds, 4),
            "method": self.method,
            "tour": [[m.item, m.placeholder] for m in self.tour],
        }
        if self.message:
            d["message"] = self.message
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict())


@dataclass(frozen=True)
class ExactResult:
    """What an exact method produced, before `solve` checks it: the best tour (None: none found), its cost, the
    proven bound, whether the tour is proven optimal, why the search ended otherwise, and its statistics."""

    tour: Tour | None
    cost: float
    bound: float
    proven: bool
    message: str
    stats: SolveStats


class SolverError(RuntimeError):
    """A solver could not run (refused size, missing backend); the message says why."""
