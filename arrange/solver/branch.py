"""Best-first branch and cut on an LP relaxation with subtour cuts, shared by the link and the arc model.

Every node re-solves the LP with its column fixings and adds violated cuts until none is left; its bound is
the Lagrangian bound of its row duals over its column bounds (`highs.lagrangian`), valid whatever the LP
solver's tolerances, so every bound the search proves rests on exact duals. Branching is reliability
branching on pseudo-costs: a column's score is the product of its estimated down and up gains; columns
whose pseudo-costs rest on fewer than `reliability` observations are strong-branched first (both children
solved), until `lookahead` of them in a row fail to beat the best score. The up child is dived into at once
(a quick incumbent), the down child queued. Fixing: columns whose root reduced cost exceeds the gap to the
incumbent are ruled out for good (the LP is rebuilt on fewer columns once many are); at every clean node,
free columns whose node reduced cost exceeds the node's gap are fixed for its subtree. Nodes hold their
fixings as column ids, so the LP may be rebuilt under them.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from arrange.problem import Problem
from arrange.solver.check import check
from arrange.solver.control import STOPPED, SolveControl
from arrange.solver.highs import MS
from arrange.solver.params import BranchParams
from arrange.solver.stats import BranchStats
from arrange.solver.types import Tour

EPS_REL = 1e-10  # nodes whose bound is within this share of the incumbent hold no cheaper tour


class Relaxation(Protocol):
    """An LP over columns named by ids 0..n_ids-1 (all or some of them in the LP) with subtour cut rows."""

    h: Any
    cols: np.ndarray  # the id of each LP column
    pos: np.ndarray  # the LP column of each id (-1: not in the LP)

    def x(self) -> np.ndarray: ...

    def lagrangian(self, lo: np.ndarray, hi: np.ndarray) -> tuple[float, np.ndarray]: ...

    def separate(self, x: np.ndarray, integral: bool) -> list[np.ndarray]: ...

    def add_cuts(self, sets: list[np.ndarray]) -> None: ...

    def tour(self, x: np.ndarray) -> Tour | None: ...

    def rebuilt(self, keep: np.ndarray) -> Relaxation | None: ...


@dataclass(frozen=True)
class Node:
    """An open node: its bound, a tie-break, its depth, the ids fixed and their values, and how it was made
    (the parent's LP value, the branching id, its side 0/1 and its LP value there; id -1 for none)."""

    bound: float
    order: int
    depth: int
    fix_ids: np.ndarray
    fix_values: np.ndarray
    parent_value: float = math.nan
    branch_id: int = -1
    side: int = -1
    branch_x: float = 0.0

    def __lt__(self, other: Node) -> bool:
        return (self.bound, self.order) < (other.bound, other.order)

    def child(self, bound: float, order: int, ids: np.ndarray, values: np.ndarray, parent_value: float,
              branch_id: int, side: int, branch_x: float) -> Node:
        return Node(bound, order, self.depth + 1, ids, values, parent_value, branch_id, side, branch_x)


@dataclass(frozen=True)
class BranchOutcome:
    """The best tour, its cost, the proven bound, whether it is optimal, why the search ended otherwise."""

    tour: Tour
    cost: float
    bound: float
    proven: bool
    message: str
    stats: BranchStats


def branch_and_cut(lp: Relaxation, n_ids: int, problem: Problem, best_tour: Tour, best_cost: float,
                   root_bound: float, root_rc: np.ndarray, rel_gap: float, deadline: float | None,
                   params: BranchParams, strong_candidates: int, control: SolveControl | None = None) -> BranchOutcome:
    """Search below the root of `lp` (its cut rows in place) for a tour cheaper than `best_tour`.

    root_bound, root_rc: the root's Lagrangian bound and the reduced cost of every id under the same duals (for
    fixing); rel_gap: nodes within this share of the incumbent are pruned, their bounds kept in the answer."""
    heap: list[Node] = []
    counter = 0
    count = {"nodes": 0, "lp_rounds": 0, "cuts": 0, "strong_lps": 0, "rebuilds": 0, "node_fixed": 0,
             "lp_failures": 0, "tolerance_branches": 0, "tolerance_unresolved": 0}
    message = ""
    # pruning tolerance: float noise, or the requested relative gap; nodes pruned only by the gap keep
    # their bound in gap_low, which then bounds the answer
    eps_tol = EPS_REL * max(1.0, best_cost)
    tol = max(eps_tol, rel_gap * best_cost)
    gap_low = math.inf

    def pruned(b: float) -> bool:
        nonlocal gap_low
        if b < best_cost - tol:
            return False
        if b < best_cost - eps_tol:
            gap_low = min(gap_low, b)
        return True

    # ids ruled out by the root reduced costs under the incumbent
    ruled_out = root_bound + np.maximum(root_rc, 0.0) > best_cost + 1e-9
    h = lp.h
    nc = 0
    cur_lo = cur_hi = np.zeros(0)
    fixed_off = np.zeros(0, dtype=bool)
    unwatch: Any = None

    def setup(new_lp: Relaxation) -> None:
        nonlocal lp, h, nc, cur_lo, cur_hi, fixed_off, unwatch
        if control is not None:  # a stop request interrupts a long LP run
            if unwatch is not None:
                unwatch()
            unwatch = control.watch(new_lp.h, "branch and cut", mip=False)
        lp, h, nc = new_lp, new_lp.h, len(new_lp.cols)
        cur_lo, cur_hi = np.zeros(nc), np.ones(nc)
        fixed_off = ruled_out[lp.cols]

    setup(lp)

    def refix() -> None:
        nonlocal ruled_out, fixed_off
        ruled_out = root_bound + np.maximum(root_rc, 0.0) > best_cost + 1e-9
        fixed_off = ruled_out[lp.cols]
        alive = np.flatnonzero(~fixed_off)
        if len(alive) < params.rebuild_share * nc:
            new = lp.rebuilt(lp.cols[alive])
            if new is not None:
                setup(new)
                count["rebuilds"] += 1

    refix()
    empty_i = np.zeros(0, dtype=np.int64)
    dive: Node | None = Node(root_bound, -1, 0, empty_i, np.zeros(0))
    # pseudo-costs by id: LP gain per unit of change in the branching column, down (0) and up (1)
    pc_sum = np.zeros((2, n_ids))
    pc_cnt = np.zeros((2, n_ids))

    def learn(cid: int, side: int, f: float, parent: float, child_value: float) -> None:
        change = f if side == 0 else 1.0 - f
        if change > 1e-9 and math.isfinite(parent):  # an infeasible child counts as reaching the incumbent
            pc_sum[side, cid] += max(min(child_value, best_cost) - parent, 0.0) / change
            pc_cnt[side, cid] += 1

    def strong(c: int, x: np.ndarray, value: float) -> tuple[float, float]:
        """LP values of both children of column c; valid bounds for them."""
        z = [math.inf, math.inf]
        for val in (0, 1):
            h.changeColsBounds(1, np.array([c], dtype=np.int32), np.array([float(val)]), np.array([float(val)]))
            h.run()
            count["strong_lps"] += 1
            status = h.getModelStatus()
            if status == MS.kOptimal:
                lo, hi = cur_lo.copy(), cur_hi.copy()
                lo[c] = hi[c] = float(val)
                z[val] = lp.lagrangian(lo, hi)[0]
            elif status != MS.kInfeasible:
                z[val] = value  # no verdict: the parent's bound
        h.changeColsBounds(1, np.array([c], dtype=np.int32), np.array([cur_lo[c]]), np.array([cur_hi[c]]))
        for val in (0, 1):
            learn(int(lp.cols[c]), val, float(x[c]), value, z[val])
        return z[0], z[1]

    def choose(x: np.ndarray, frac: np.ndarray, value: float) -> tuple[int, dict[int, float]]:
        """Reliability branching: the column to branch on and bounds for its children."""
        cand = np.flatnonzero(frac < 0.5 - 1e-9)
        ids = lp.cols[cand]
        f = x[cand]
        seen = pc_cnt > 0
        avg = [float(pc_sum[k][seen[k]].sum() / max(1.0, pc_cnt[k][seen[k]].sum())) if seen[k].any() else 1.0
               for k in (0, 1)]
        psi = [np.where(pc_cnt[k, ids] > 0, pc_sum[k, ids] / np.maximum(pc_cnt[k, ids], 1.0), avg[k]) for k in (0, 1)]
        score = np.maximum(f * psi[0], 1e-6) * np.maximum((1.0 - f) * psi[1], 1e-6)
        reliable = np.minimum(pc_cnt[0, ids], pc_cnt[1, ids]) >= params.reliability
        order = np.argsort(-score, kind="stable")
        best_score, best_k, tries, idle = -math.inf, int(order[0]), 0, 0
        child = {0: value, 1: value}
        for k in order.tolist():
            if reliable[k]:
                sc = float(score[k])
                zs = None
            elif tries < strong_candidates:
                tries += 1
                z0, z1 = strong(int(cand[k]), x, value)
                zs = (z0, z1)
                sc = max(min(z0, best_cost) - value, 1e-6) * max(min(z1, best_cost) - value, 1e-6)
            else:
                continue
            if sc > best_score:
                best_score, best_k, idle = sc, k, 0
                child = {0: value, 1: value} if zs is None else {0: max(value, zs[0]), 1: max(value, zs[1])}
            else:
                idle += 1
                if idle >= params.lookahead:
                    break
        return int(cand[best_k]), child

    while dive is not None or heap:
        if count["nodes"] >= params.max_nodes:
            message = f"node limit {params.max_nodes} reached"
            break
        if deadline is not None and time.perf_counter() >= deadline:
            message = "time limit reached"
            break
        if control is not None:
            if control.stop_requested:
                message = STOPPED
                break
            if control.due():
                low = min([nd.bound for nd in heap] + ([dive.bound] if dive is not None else []) + [gap_low])
                control.update(f"branch and cut, {count['nodes']} nodes, {len(heap) + (dive is not None)} open",
                               best_cost, max(root_bound, low))
        if dive is not None:
            node, dive = dive, None
        else:
            node = heapq.heappop(heap)
        if pruned(node.bound):
            continue
        fix_l, fix_v = node.fix_ids, node.fix_values
        if np.any(ruled_out[fix_l] & (fix_v > 0.5)):
            continue  # a column fixed to 1 here was ruled out since: no cheaper tour below this node
        fix_c = lp.pos[fix_l]
        present = fix_c >= 0  # ids ruled out and dropped from the LP are at 0 anyway
        fix_c, fix_cv = fix_c[present], fix_v[present]
        count["nodes"] += 1
        lo = np.zeros(nc)
        hi = np.where(fixed_off, 0.0, 1.0)
        lo[fix_c] = fix_cv
        hi[fix_c] = fix_cv
        diff = np.flatnonzero((lo != cur_lo) | (hi != cur_hi)).astype(np.int32)
        if len(diff):
            h.changeColsBounds(len(diff), diff, lo[diff], hi[diff])
            cur_lo, cur_hi = lo, hi
        value = math.inf
        x = np.zeros(0)
        node_rc = np.zeros(0)
        clean = False
        for _ in range(params.max_lp_rounds):
            h.run()
            status = h.getModelStatus()
            if status != MS.kOptimal:
                value = math.inf
                if status != MS.kInfeasible:  # no verdict from the LP solver: the node's bound stays in the answer
                    gap_low = min(gap_low, node.bound)
                    count["lp_failures"] += 1
                break
            count["lp_rounds"] += 1
            value, node_rc = lp.lagrangian(cur_lo, cur_hi)
            if value >= best_cost - tol:
                break
            x = lp.x()
            sets = lp.separate(x, bool(np.all(np.abs(x - np.rint(x)) < 1e-9)))
            if sets:
                lp.add_cuts(sets)
                count["cuts"] += len(sets)
                continue
            clean = True
            break
        if node.branch_id >= 0:
            learn(node.branch_id, node.side, node.branch_x, node.parent_value, value)
        if pruned(value):
            continue
        frac = np.abs(x - 0.5)
        j = int(np.argmin(frac))
        if frac[j] > 0.5 - 1e-9:  # integral and one part: a tour
            tour = lp.tour(x)
            if tour is None:
                continue
            # within its tolerances the LP solver may stop at a tour that is not the node's cheapest: the
            # exact duals then leave room below it; the column whose reduced cost is most off gets branched on
            free = (cur_lo == 0.0) & (cur_hi == 1.0)
            off_by = np.where(free, np.where(x > 0.5, -node_rc, node_rc), np.inf)
            k_off = int(np.argmin(off_by)) if len(off_by) else -1
            id_off = int(lp.cols[k_off]) if k_off >= 0 else -1
            cost = check(problem, tour).cost
            if cost < best_cost:
                best_tour, best_cost = tour, cost
                eps_tol = EPS_REL * max(1.0, best_cost)
                tol = max(eps_tol, rel_gap * best_cost)
                refix()
            if pruned(value):
                continue
            if id_off < 0 or not off_by[k_off] < 0.0:
                gap_low = min(gap_low, value)  # nothing to branch on: the bound stays in the answer
                count["tolerance_unresolved"] += 1
                continue
            count["tolerance_branches"] += 1
            for side in (0, 1):
                heapq.heappush(heap, node.child(value, counter, np.append(fix_l, id_off),
                                                np.append(fix_v, float(side)), value, -1, side, 0.0))
                counter += 1
            continue
        if clean:
            # reduced-cost fixing for the subtree: the node's duals bound every tour below it
            slack = best_cost - value
            free = (cur_lo == 0.0) & (cur_hi == 1.0)
            off = np.flatnonzero(free & (node_rc > slack + 1e-9))
            on1 = np.flatnonzero(free & (node_rc < -slack - 1e-9))
            if len(off) or len(on1):
                fix_l = np.concatenate([fix_l, lp.cols[off], lp.cols[on1]])
                fix_v = np.concatenate([fix_v, np.zeros(len(off)), np.ones(len(on1))])
                count["node_fixed"] += len(off) + len(on1)
        j, child = choose(x, frac, value)
        cid = int(lp.cols[j])
        fj = float(x[j])
        if not pruned(child[0]):
            heapq.heappush(heap, node.child(child[0], counter, np.append(fix_l, cid), np.append(fix_v, 0.0), value,
                                            cid, 0, fj))
            counter += 1
        if not pruned(child[1]):
            dive = node.child(child[1], counter, np.append(fix_l, cid), np.append(fix_v, 1.0), value, cid, 1, fj)
            counter += 1
    if unwatch is not None:
        unwatch()
    stats = BranchStats(columns=nc, **count)
    if dive is None and all(nd.bound >= best_cost - tol for nd in heap):
        low = min([gap_low] + [nd.bound for nd in heap if nd.bound < best_cost - eps_tol])
        if low >= best_cost - eps_tol:
            return BranchOutcome(best_tour, best_cost, best_cost, True, "", stats)
        why = "stopped at the requested relative gap" if rel_gap > 0 else "LP tolerances left nodes unresolved"
        return BranchOutcome(best_tour, best_cost, low, False, why, stats)
    open_bounds = [nd.bound for nd in heap] + ([dive.bound] if dive is not None else []) + [gap_low]
    bound = min(best_cost, max(root_bound, min(open_bounds)))
    return BranchOutcome(best_tour, best_cost, bound, False, message, stats)
