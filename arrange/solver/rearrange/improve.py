"""Local search on a move sequence, with kicks: relocate a run of one to three consecutive moves, reverse a run,
exchange the end spots of two items, or send an item's last move to a free spot; then perturb the best plan
(exchange two neighbouring runs, exchange two end spots) and search again (iterated local search).

A plan is a list of moves (item, placeholder). Every neighbour's change of cost is computed for the whole
neighbourhood at once from the fixed pick and place points of the moves (one compiled pass, `movegains`);
candidates that improve are simulated in order of their gain (`Sim.cost`: occupancy move by move and the end
state), and the first that passes is taken. The kicks come from a seeded generator and their number is fixed,
so the same plan comes back on every run unless the deadline stops the search first.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from arrange.solver.control import SolveControl, stopped
from arrange.solver.movegains import neighbour_gains
from arrange.solver.rearrange.layout import Layout
from arrange.solver.types import Move, Tour

KICKS = 150  # perturbations after the first descent, at most
KICKS_PER_MOVE = 5  # and at most this many per move of the plan (small plans reach their best in few)
GAIN = 1e-12  # a change smaller than this is no improvement
STRENGTH = 6  # most perturbations in one kick
TRIES = 40  # improving candidates simulated per step before the search gives up on the step

Plan = list[tuple[int, int]]


class Sim:
    """Feasibility and cost of move sequences for one problem, and the fixed points of a sequence's moves."""

    def __init__(self, layout: Layout) -> None:
        p = layout.problem
        self.n, self.m = layout.n, layout.m
        self.ixy = p.item_xy.tolist()
        self.pxy = p.place_xy.tolist()
        self.place_xy = np.asarray(p.place_xy, dtype=float)
        self.start, self.end = tuple(p.start), tuple(p.end)
        self.pick = p.pick_cost
        self.may_stand = p.may_stand
        self.may_end = p.may_end
        self.at = layout.start_spot.tolist()
        self.at_arr = layout.start_spot
        self.fill_mask = layout.fill
        self.fill = np.flatnonzero(layout.fill).tolist()

    def cost(self, plan: Plan) -> float | None:
        """The plan's cost, or None when a move meets an occupied spot or the end state breaks a rule."""
        where = list(self.at)
        moved = [False] * self.n
        holder = {q: i for i, q in enumerate(where) if q >= 0}
        arm = self.start
        total = 0.0
        for i, q in plan:
            if q in holder or not self.may_stand[i, q]:
                return None
            pick = self.pxy[where[i]] if moved[i] else self.ixy[i]
            total += math.dist(arm, pick) + math.dist(pick, self.pxy[q]) + self.pick
            if where[i] >= 0 and holder.get(where[i]) == i:
                del holder[where[i]]
            where[i] = q
            moved[i] = True
            holder[q] = i
            arm = self.pxy[q]
        for i, q in enumerate(where):
            if q < 0 or not self.may_end[i, q]:
                return None
        if any(q not in holder for q in self.fill):
            return None
        return total + math.dist(arm, self.end)

    def points(self, plan: Plan) -> tuple[np.ndarray, np.ndarray]:
        """(n+1, 2) arrays: the start then every move's place point, and every move's pick point then the end."""
        where = list(self.at)
        moved = [False] * self.n
        picks = []
        for i, q in plan:
            picks.append(self.pxy[where[i]] if moved[i] else self.ixy[i])
            where[i], moved[i] = q, True
        tail = np.array([self.start] + [self.pxy[q] for _, q in plan], dtype=float)
        head = np.array(picks + [self.end], dtype=float)
        return tail, head


def _last_moves(plan: Plan) -> list[int]:
    """The position in the plan of each moving item's last move, items in the order of their first move."""
    last: dict[int, int] = {}
    for k, (i, _) in enumerate(plan):
        last[i] = k
    return list(last.values())


def candidates(sim: Sim, plan: Plan, limit: int = TRIES) -> tuple[np.ndarray, np.ndarray]:
    """The neighbours that the fixed-point arithmetic says are cheaper, best first, at most `limit`: their
    changes of cost, and rows (kind, a, b, c). Kinds: 0 relocate run [a, a+c) before move b; 1 reverse run
    [a, b]; 2 exchange the end spots of moves a and b; 3 send move a to placeholder b (one compiled pass,
    `movegains`)."""
    tail, head = sim.points(plan)
    fin, items, spots, loose, free = _end_moves(sim, plan)
    g, rows = neighbour_gains(tail, head, sim.place_xy, sim.may_end, fin, items, spots, loose, free, GAIN)
    order = np.argsort(g, kind="stable")[:limit]
    return g[order], rows[order]


def _end_moves(sim: Sim, plan: Plan) -> tuple[np.ndarray, ...]:
    """The positions of the items' last moves (sorted), their items and spots, which of them end off the fill
    spots, and the spots that are not fill spots and that nobody ends on."""
    fin = np.array(sorted(_last_moves(plan)), dtype=np.int64)
    items = np.array([plan[k][0] for k in fin], dtype=np.int64)
    spots = np.array([plan[k][1] for k in fin], dtype=np.int64)
    taken = np.zeros(sim.m, dtype=bool)
    taken[spots] = True
    moved = np.zeros(sim.n, dtype=bool)
    moved[items] = True
    stays = np.flatnonzero(~moved & (sim.at_arr >= 0))
    taken[sim.at_arr[stays]] = True
    free = np.flatnonzero(~taken & ~sim.fill_mask)
    loose = np.flatnonzero(~sim.fill_mask[spots])
    return fin, items, spots, loose, free


def apply(plan: Plan, kind: int, a: int, b: int, c: int) -> Plan:
    """The neighbour that a row of `candidates` names."""
    if kind == 0:
        run = plan[a:a + c]
        rest = plan[:a] + plan[a + c:]
        at = b if b < a else b - c
        return rest[:at] + run + rest[at:]
    if kind == 1:
        return plan[:a] + plan[a:b + 1][::-1] + plan[b + 1:]
    new = list(plan)
    if kind == 2:
        (ia, qa), (ib, qb) = plan[a], plan[b]
        new[a], new[b] = (ia, qb), (ib, qa)
    else:
        new[a] = (plan[a][0], b)
    return new


def contract(plan: Plan, at: list[int]) -> Plan:
    """The plan with every two moves of one item in a row made one (onto a spot and straight off it again: the
    second move's spot was free for the first already); both go when the item comes back to where it stood.
    `at`: each item's start spot (-1: lying free)."""
    out: Plan = []
    origin: list[int] = []  # where the item of each kept move stood before it
    where: dict[int, int] = dict(enumerate(at))
    for i, q in plan:
        if out and out[-1][0] == i:
            before = origin.pop()
            out.pop()
            if before != q:
                out.append((i, q))
                origin.append(before)
        else:
            out.append((i, q))
            origin.append(where[i])
        where[i] = q
    return out


def _descend(sim: Sim, plan: Plan, cost: float, out_of_time: Callable[[], bool]) -> tuple[Plan, float]:
    """Best-improvement descent to a local optimum of all four neighbourhoods, with moves in a row of one
    item contracted (`contract`) whenever that is cheaper."""
    while not out_of_time():
        short = contract(plan, sim.at)
        if short != plan and (value := sim.cost(short)) is not None and value < cost - GAIN:
            plan, cost = short, value
            continue
        for kind, a, b, c in candidates(sim, plan)[1].tolist():
            cand = apply(plan, kind, a, b, c)
            value = sim.cost(cand)
            if value is not None and value < cost - GAIN:
                plan, cost = cand, value
                break
        else:
            break
    return plan, cost


def _kick(sim: Sim, plan: Plan, rng: np.random.Generator) -> Plan:
    """One to `STRENGTH` feasible perturbations of the plan in a row (a single one rarely leaves the valley of
    a local optimum)."""
    for _ in range(int(rng.integers(1, STRENGTH + 1))):
        plan = _perturb(sim, plan, rng) or plan
    return plan


def _perturb(sim: Sim, plan: Plan, rng: np.random.Generator) -> Plan | None:
    """A feasible perturbation of the plan: two neighbouring runs exchanged, or two end spots exchanged."""
    n = len(plan)
    for _ in range(20):
        if n >= 4 and rng.random() < 0.6:
            a = int(rng.integers(0, n - 2))
            b = min(n - 1, a + 1 + int(rng.integers(0, 6)))
            c = min(n, b + 1 + int(rng.integers(0, 6)))
            cand = plan[:a] + plan[b:c] + plan[a:b] + plan[c:]
        else:
            ks = _last_moves(plan)
            ka = ks[int(rng.integers(0, len(ks)))]
            ia, qa = plan[ka]
            mates = [k for k in ks if k != ka and sim.may_end[ia, plan[k][1]] and sim.may_end[plan[k][0], qa]]
            if not mates:
                continue
            kb = mates[int(rng.integers(0, len(mates)))]
            ib, qb = plan[kb]
            cand = list(plan)
            cand[ka], cand[kb] = (ia, qb), (ib, qa)
        if sim.cost(cand) is not None:
            return cand
    return None


def improve(layout: Layout, tour: Tour, deadline: float | None = None, kicks: int | None = None,
            seed: int = 0, control: SolveControl | None = None) -> Tour:
    """A plan at least as cheap as `tour`: a descent, then `kicks` perturbations of the best plan (None: KICKS,
    or KICKS_PER_MOVE per move if fewer) each followed by a descent (stopped early by `deadline`, a
    `time.perf_counter()` value, or a stop request through `control`, which sees the best cost as progress)."""
    sim = Sim(layout)
    plan = [(mv.item, mv.placeholder) for mv in tour]
    cost = sim.cost(plan)
    if cost is None:
        return tour

    def out_of_time() -> bool:
        return (deadline is not None and time.perf_counter() > deadline) or stopped(control)

    best, best_cost = _descend(sim, plan, cost, out_of_time)
    rng = np.random.default_rng(seed)
    if kicks is None:
        kicks = min(KICKS, KICKS_PER_MOVE * len(best))
    for _ in range(kicks if len(best) >= 2 else 0):
        if out_of_time():
            break
        cand = _kick(sim, best, rng)
        value = sim.cost(cand)
        if value is None:  # pragma: no cover - every perturbation is simulated before it is kept
            continue
        cand, value = _descend(sim, cand, value, out_of_time)
        if value < best_cost - GAIN:
            best, best_cost = cand, value
        if control is not None:
            control.update("local search from the greedy plan", incumbent=best_cost)
    return tuple(Move(i, q) for i, q in best)
