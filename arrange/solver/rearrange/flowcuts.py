"""Two-path precedence cuts for the event model: when X must come before Y, the route from O to Y runs through
X, so the arcs hold a path O -> X and, arc-disjoint from it, a path X -> Y.

The order cuts ask for each of the two paths alone; an LP answer often meets both with the same fractional arcs
(two half tours, each using what the other leaves). The joint condition is a two-commodity flow of value
vis(Y) each within the arcs' values. Its LP dual gives potentials p (for O -> X) and q (for X -> Y), with
p_O = q_X = 0, p_X + q_Y = 1 and both in [0, 1]; every plan meets sum_a w_a x_a >= vis(Y) for
w_a = max(0, p_head - p_tail, q_head - q_tail) (weak duality with flow 1), and an LP answer whose two-flow value
is below vis(Y) violates the cut of the dual optimum. Separated by one small HiGHS LP per pair on the support of
x; on 32-piece chess rearrangements these cuts lift the direct model's root bound to the optimum on some
instances (reti_tartakower_1910_reset: 4.895 -> 5.058).
"""

from __future__ import annotations

import numpy as np

from arrange.solver.highs import INF, MS, new_highs
from arrange.solver.rearrange.events import FINAL, IMPLIED, PICK, EventModel, FlowCut


def separate_flows(model: EventModel, x: np.ndarray, tol: float = 1e-6, max_cuts: int = 50) -> list[FlowCut]:
    """Violated two-path cuts of the column vector x (arcs then visits), for the pairs "P_j before the final
    arrival at j's start spot" whose arrival is visited."""
    na = model.n_arcs
    xa = x[:na]
    vis = x[na:]
    on = np.flatnonzero(xa > tol)
    if not len(on) or not len(model.pairs):
        return []
    found: list[tuple[float, FlowCut]] = []
    for a, b, mode in model.pairs.tolist():
        # a piece leaves its square before another arrives there for good (not the buffer copies' own order)
        if mode != IMPLIED or model.kind[a] != PICK or model.kind[b] != FINAL:
            continue
        need = float(vis[model.vis_of[b]])
        if need <= 1e-3:
            continue
        value, p, q = _two_flow_dual(model, on, xa[on], a, b)
        if value >= need - 1e-4:
            continue
        w = np.maximum(0.0, np.maximum(p[model.head] - p[model.tail], q[model.head] - q[model.tail]))
        arcs = np.flatnonzero(w > 1e-9)
        found.append((value - need, FlowCut(tuple(arcs.tolist()), tuple(w[arcs].tolist()), int(b))))
    found.sort(key=lambda t: t[0])
    return [c for _, c in found[:max_cuts]]


def _two_flow_dual(model: EventModel, arcs: np.ndarray, cap: np.ndarray, x_node: int,
                   y_node: int) -> tuple[float, np.ndarray, np.ndarray]:
    """min sum(cap * w) over w >= 0, p, q in [0, 1] with p_O = q_X = 0, p_X + q_Y = 1, w_a >= p_v - p_u and
    w_a >= q_v - q_u on every arc a = (u, v) of `arcs`: the largest two-path flow within `cap`, and p, q."""
    nn = model.n_nodes
    k = len(arcs)
    h = new_highs()  # quiet, presolve off, one thread
    lo = np.zeros(2 * nn + k)
    hi = np.concatenate([np.ones(2 * nn), np.full(k, INF)])
    hi[model.O] = 0.0
    hi[nn + x_node] = 0.0
    cost = np.concatenate([np.zeros(2 * nn), cap])
    h.addCols(2 * nn + k, cost, lo, hi, 0, np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int32), np.zeros(0))
    tail, head = model.tail[arcs], model.head[arcs]
    w_col = 2 * nn + np.arange(k)
    # w_a - p_v + p_u >= 0 and w_a - q_v + q_u >= 0
    idx = np.stack([np.concatenate([w_col, w_col]),
                    np.concatenate([head, nn + head]),
                    np.concatenate([tail, nn + tail])], axis=1).ravel().astype(np.int32)
    val = np.tile([1.0, -1.0, 1.0], 2 * k)
    starts = (3 * np.arange(2 * k)).astype(np.int32)
    h.addRows(2 * k, np.zeros(2 * k), np.full(2 * k, INF), len(idx), starts, idx, val)
    h.addRow(1.0, 1.0, 2, np.array([x_node, nn + y_node], dtype=np.int32), np.array([1.0, 1.0]))
    h.run()
    if h.getModelStatus() != MS.kOptimal:
        return np.inf, np.zeros(nn), np.zeros(nn)
    col = np.asarray(h.getSolution().col_value)
    return float(h.getInfo().objective_function_value), col[:nn], col[nn:2 * nn]
