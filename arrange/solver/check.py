"""An independent verifier: is a tour feasible for a problem, and what does it cost?

This module shares no code with the solvers on purpose; every `Solution.cost`
comes from here. A rearrangement problem (`Problem.is_rearrangement`) is checked by
simulating where every item stands, move by move (`_check_rearrangement`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from arrange.solver.types import Move, Tour

if TYPE_CHECKING:
    from arrange.problem import Problem


@dataclass(frozen=True)
class TourCheck:
    """The verdict on a tour: feasible or not (with reasons), and its recomputed cost."""

    feasible: bool
    cost: float
    errors: tuple[str, ...] = ()


class InfeasibleTourError(ValueError):
    """A tour breaks the problem's rules; the message lists every broken rule."""


def _d(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    return math.sqrt(sum((x - y) * (x - y) for x, y in zip(a, b, strict=True)))


def _move_fault(k: int, mv: object, n: int, m: int) -> str | None:
    """Why `tour[k]` names no move of a problem with n items and m placeholders, or None when it does."""
    if not isinstance(mv, Move):
        return f"tour[{k}]: not a Move: {mv!r}"
    if not 0 <= mv.item < n:
        return f"tour[{k}]: item {mv.item} does not exist (items are 0..{n - 1})"
    if not 0 <= mv.placeholder < m:
        return f"tour[{k}]: placeholder {mv.placeholder} does not exist (placeholders are 0..{m - 1})"
    return None


def check(problem: Problem, tour: Tour) -> TourCheck:
    """Verify every rule (each item once, same-type free placeholder, section order) and recompute the cost
    (every leg, plus `pick_cost` per move)."""
    if problem.is_rearrangement:
        return _check_rearrangement(problem, tour)
    errors: list[str] = []
    n, m = problem.n_items, problem.n_placeholders
    seen_items: set[int] = set()
    used: set[int] = set()
    last_section: int | None = None
    pos = problem.start
    cost = 0.0
    for k, mv in enumerate(tour):
        fault = _move_fault(k, mv, n, m)
        if fault:
            errors.append(fault)
            continue
        i, p = mv.item, mv.placeholder
        item, ph = problem.items[i], problem.placeholders[p]
        if i in seen_items:
            errors.append(f"tour[{k}]: item {i} moved twice")
        if p in used:
            errors.append(f"tour[{k}]: placeholder {p} used twice")
        if item.type != ph.type:
            errors.append(f"tour[{k}]: item {i} of type {item.type!r} into placeholder {p} of type {ph.type!r}")
        if last_section is not None and item.section < last_section:
            errors.append(f"tour[{k}]: item {i} of section {item.section} after section {last_section}")
        seen_items.add(i)
        used.add(p)
        last_section = item.section if last_section is None else max(last_section, item.section)
        cost += _d(pos, item.pos) + _d(item.pos, ph.pos) + problem.pick_cost
        pos = ph.pos
    missing = sorted(set(range(n)) - seen_items)
    if missing:
        errors.append(f"items never moved: {missing}")
    cost += _d(pos, problem.end)
    return TourCheck(not errors, cost, tuple(errors))


# --- rearrangement: items that stand on placeholders -----------------------------------------------


def _check_rearrangement(problem: Problem, tour: Tour) -> TourCheck:
    """Simulate the tour: each move picks an item where it stands now and puts it on a placeholder that is
    free at that moment and takes its type ("*" takes any); at the end every item stands on a placeholder
    it may end on, every `fill` placeholder holds one and every `keep_empty` one is empty. The cost is every
    leg (start -> pick -> place -> ... -> end) plus `pick_cost` per move; an item is picked at its `pos` the
    first time, at the centre of its placeholder after that."""
    errors: list[str] = []
    n, m = problem.n_items, problem.n_placeholders
    where: list[int | None] = [it.at for it in problem.items]  # None: still lying free at its `pos`
    moved = [False] * n
    holder: dict[int, int] = {p: i for i, p in enumerate(where) if p is not None}
    arm = problem.start
    cost = 0.0
    for k, mv in enumerate(tour):
        fault = _move_fault(k, mv, n, m)
        if fault:
            errors.append(fault)
            continue
        i, p = mv.item, mv.placeholder
        item, ph = problem.items[i], problem.placeholders[p]
        if p in holder:
            errors.append(f"tour[{k}]: item {i} onto placeholder {p}, which is occupied by item {holder[p]}")
        if ph.type != "*" and ph.type != item.type:
            errors.append(f"tour[{k}]: item {i} of type {item.type!r} onto placeholder {p} of type {ph.type!r}")
        here = where[i]
        pick = problem.placeholders[here].pos if moved[i] and here is not None else item.pos
        moved[i] = True
        cost += _d(arm, pick) + _d(pick, ph.pos) + problem.pick_cost
        arm = ph.pos
        if here is not None and holder.get(here) == i:
            del holder[here]
        where[i] = p
        holder.setdefault(p, i)
    cost += _d(arm, problem.end)
    for i, spot in enumerate(where):
        item = problem.items[i]
        if spot is None:
            errors.append(f"item {i} is left free where it lay (it was never moved onto a placeholder)")
            continue
        ph = problem.placeholders[spot]
        if ph.keep_empty:
            errors.append(f"keep_empty placeholder {spot} is left holding item {i}")
        elif ph.type != "*" and ph.type != item.type:
            errors.append(f"item {i} of type {item.type!r} is left on placeholder {spot} of type {ph.type!r}")
    for q, ph in enumerate(problem.placeholders):
        if ph.fill and q not in holder:
            errors.append(f"fill placeholder {q} is left empty")
    return TourCheck(not errors, cost, tuple(errors))


def tour_cost(problem: Problem, tour: Tour) -> float:
    """The cost of a feasible tour; raises `InfeasibleTourError` listing the broken rules."""
    res = check(problem, tour)
    if not res.feasible:
        raise InfeasibleTourError("; ".join(res.errors))
    return res.cost
