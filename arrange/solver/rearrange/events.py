"""The event-routing model of a rearrangement, independent of any MIP library.

Every pick and every place happens at a known point, so the arm's route is a path through events:

- `P_i`: the first pick of item i, at its `pos` (visited iff i moves; fixed to 1 when it may not stay);
- `F_q`: the final arrival at placeholder q (an item is put there and stays);
- `Bin_qk`, `Bout_qk` (k = 0 .. K_q - 1): the k-th time q holds an item in passing, put there and picked
  up again later (one visit variable for the pair);
- `O` and `Z`: the start and the end.

Arcs: carry `P_i -> F_q` (q takes i at the end), `P_i -> Bin_qk` (q takes i's type or "*"),
`Bout_qk -> F_q'` (a second move out of a buffer); empty moves from a place event (or O) to the next
pick event (or Z). Cost: the leg's length, plus `pick_cost` on carries.

Rows: O leaves once, Z is entered once, every other event is entered and left as often as it is visited.
A spot's final occupancy is its arrival plus its first occupant if that one stays (`a_q + 1 - v_j`): 1 on a
`fill` spot, at most 1 elsewhere, and a spot holds an item in passing only after its occupant left
(`b_qk <= v_j`), copy k + 1 only after copy k (`b_q,k+1 <= b_qk`). The item picked at `Bout_qk` is the one
put at `Bin_qk`: per type t, arcs from `Bout_qk` to spots typed t carry no more than items of type t
brought to `Bin_qk` (spots "*" take any type).

Order: the path must reach every visited event from O and must visit X before Y for the pairs: `P_j`
before any arrival at j's start spot; `Bin_qk` before `Bout_qk`; `Bout_qk` before `Bin_q,k+1`; `Bout_qk`
before `F_q`. Position rows (`order_rows`: u_w >= u_v + 1 on a used arc, u_Y >= u_X + 1 on a pair) make
the model complete; the strength comes from cuts separated on the LP: subtour cuts `x(in(S)) >= vis(u)`
for u in S, O not in S; order cuts `x(in(S)) >= vis(Y)` for every S holding O and Y but neither X nor Z
(the path leaves S before X and must come back for Y), `x(in(S)) >= vis(X) + vis(Y) - 1` when Y may be
visited without X (both by max flow); conflict rows `x(A) <= |A| - 1` for arc sets A that close a cycle
of "before" with the pairs (by shortest paths); two-path cuts (`flowcuts`) when X must come before Y: the
arcs hold a path O -> X and, disjoint from it, a path X -> Y.

The model holds every plan in which each item moves at most twice (to its end spot, or first to a spot
it passes through) and each placeholder holds at most K_q items in passing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arrange.solver.rearrange.layout import Layout
from arrange.solver.types import Move, Tour
from arrange.solver.unique import sorted_unique

PICK, FINAL, BIN, BOUT, START, END = 0, 1, 2, 3, 4, 5
IMPLIED, BOTH = 0, 1  # precedence pairs: vis(Y) <= vis(X) holds by the rows, or both may be visited alone


@dataclass(frozen=True)
class CutRow:
    """x(in(S)) - sum(vis coefficients) >= rhs, for the node set S (bool mask over nodes)."""

    side: np.ndarray
    vis_nodes: tuple[int, ...]
    rhs: float


@dataclass(frozen=True)
class ConflictRow:
    """x(arcs) <= len(arcs) - 1: these arcs together with precedence pairs close a cycle of "before"."""

    arcs: tuple[int, ...]


@dataclass(frozen=True)
class FlowCut:
    """sum(coefs * x[arcs]) - vis(node) >= 0: a two-path cut (`flowcuts`)."""

    arcs: tuple[int, ...]
    coefs: tuple[float, ...]
    vis_node: int


class EventModel:
    """Nodes, arcs, visit columns and base rows of one problem; maps between column vectors and tours."""

    def __init__(self, layout: Layout, buffer_uses: int | np.ndarray, travel_weight: float = 1.0,
                 move_weight: float | None = None) -> None:
        """`buffer_uses`: K_q, how many items a placeholder may hold in passing (one number for all, or one per
        placeholder)."""
        self.layout = layout
        p = layout.problem
        n, m = layout.n, layout.m
        may_end, may_stand = p.may_end, p.may_stand
        s = layout.start_spot
        self.move_weight = p.pick_cost if move_weight is None else move_weight
        # final spots: where some item may end (only fill spots when every item must end on one)
        has_end = may_end.any(axis=0)
        if int(layout.fill.sum()) == n:
            has_end &= layout.fill
        final_spots = np.flatnonzero(has_end)
        # spots that may hold an item in passing, and how many times
        passer = may_stand & (s[:, None] != np.arange(m)[None, :])
        n_pass = passer.sum(axis=0)
        copies: list[tuple[int, int]] = []
        uses = np.broadcast_to(buffer_uses, (m,))
        for q in np.flatnonzero(n_pass > 0).tolist():
            for k in range(min(int(uses[q]), int(n_pass[q]))):
                copies.append((q, k))
        self.final_spots = final_spots
        self.copies = copies
        nf, nc = len(final_spots), len(copies)
        # node ids
        self.P = np.arange(n)
        self.F = n + np.arange(nf)
        self.BIN = n + nf + np.arange(nc)
        self.BOUT = n + nf + nc + np.arange(nc)
        self.O = n + nf + 2 * nc
        self.Z = self.O + 1
        self.n_nodes = self.Z + 1
        kind = np.empty(self.n_nodes, dtype=np.int8)
        spot = np.full(self.n_nodes, -1, dtype=np.int64)
        kind[self.P], kind[self.F], kind[self.BIN], kind[self.BOUT] = PICK, FINAL, BIN, BOUT
        kind[self.O], kind[self.Z] = START, END
        spot[self.F] = final_spots
        copy_spot = np.array([q for q, _ in copies], dtype=np.int64)
        spot[self.BIN] = copy_spot
        spot[self.BOUT] = copy_spot
        self.kind, self.spot = kind, spot
        self.f_node = {int(q): int(self.F[k]) for k, q in enumerate(final_spots)}
        self.copy_index = {c: k for k, c in enumerate(copies)}
        xy = np.zeros((self.n_nodes, p.dim))
        xy[self.P] = p.item_xy
        xy[self.F] = p.place_xy[final_spots]
        if nc:
            xy[self.BIN] = p.place_xy[copy_spot]
            xy[self.BOUT] = p.place_xy[copy_spot]
        xy[self.O] = p.start
        xy[self.Z] = p.end
        self.xy = xy
        # visit columns: v_i, a_q, b_qk
        self.n_vis = n + nf + nc
        vis = np.full(self.n_nodes, -1, dtype=np.int64)
        vis[self.P] = np.arange(n)
        vis[self.F] = n + np.arange(nf)
        vis[self.BIN] = n + nf + np.arange(nc)
        vis[self.BOUT] = n + nf + np.arange(nc)
        self.vis_of = vis

        tails: list[np.ndarray] = []
        heads: list[np.ndarray] = []
        carry: list[np.ndarray] = []
        must_move = ~layout.can_stay

        def add(t: np.ndarray, h: np.ndarray, is_carry: bool) -> None:
            tails.append(t.astype(np.int64))
            heads.append(h.astype(np.int64))
            carry.append(np.full(len(t), is_carry))

        # empty moves: O -> P_i (and O -> Z when nothing must move)
        add(np.full(n, self.O), self.P, False)
        if not must_move.any():
            add(np.array([self.O]), np.array([self.Z]), False)
        place_nodes = np.concatenate([self.F, self.BIN])
        pick_nodes = np.concatenate([self.P, self.BOUT])
        pl, pk = np.meshgrid(place_nodes, pick_nodes, indexing="ij")
        pl, pk = pl.ravel(), pk.ravel()
        ok = np.ones(len(pl), dtype=bool)
        # never pick an item at its start spot after an arrival there, nor at the spot just used
        is_p = kind[pk] == PICK
        ok &= ~(is_p & (s[np.where(is_p, pk, 0)] == spot[pl]) & (s[np.where(is_p, pk, 0)] >= 0))
        ok &= ~((kind[pk] == BOUT) & (spot[pk] == spot[pl]))
        add(pl[ok], pk[ok], False)
        add(self.F, np.full(nf, self.Z), False)
        # carries
        ii, qq = np.nonzero(may_end[:, final_spots] & (s[:, None] != final_spots[None, :]))
        add(self.P[ii], self.F[qq], True)
        if nc:
            ii, cc = np.nonzero(passer[:, copy_spot])
            add(self.P[ii], self.BIN[cc], True)
            # out of a buffer: to a final spot that some item able to pass through q may end on
            reach = (passer[:, copy_spot].T.astype(np.int64) @ may_end[:, final_spots].astype(np.int64)) > 0
            reach &= copy_spot[:, None] != final_spots[None, :]
            cc, ff = np.nonzero(reach)
            add(self.BOUT[cc], self.F[ff], True)
        self.tail = np.concatenate(tails)
        self.head = np.concatenate(heads)
        self.is_carry = np.concatenate(carry)
        self.n_arcs = len(self.tail)
        length = np.sqrt(((xy[self.tail] - xy[self.head]) ** 2).sum(axis=1))
        self.length = length
        self.cost = travel_weight * length + self.move_weight * self.is_carry
        self.arc_index = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(self.tail, self.head, strict=True))}

        # visit bounds
        lo = np.zeros(self.n_vis)
        hi = np.ones(self.n_vis)
        lo[:n] = must_move.astype(float)
        self.vis_lower, self.vis_upper = lo, hi
        self._build_rows()
        self.pairs = self._precedence_pairs()

    # --- rows ------------------------------------------------------------------------------------------
    def _build_rows(self) -> None:
        lay = self.layout
        na = self.n_arcs
        rows_idx: list[list[int]] = []
        rows_val: list[list[float]] = []
        lo: list[float] = []
        hi: list[float] = []

        def row(idx: list[int], val: list[float], a: float, b: float) -> None:
            rows_idx.append(idx)
            rows_val.append(val)
            lo.append(a)
            hi.append(b)

        out_arcs: list[list[int]] = [[] for _ in range(self.n_nodes)]
        in_arcs: list[list[int]] = [[] for _ in range(self.n_nodes)]
        for k, (a, b) in enumerate(zip(self.tail.tolist(), self.head.tolist(), strict=True)):
            out_arcs[a].append(k)
            in_arcs[b].append(k)
        self.in_arcs, self.out_arcs = in_arcs, out_arcs
        row(out_arcs[self.O], [1.0] * len(out_arcs[self.O]), 1.0, 1.0)
        row(in_arcs[self.Z], [1.0] * len(in_arcs[self.Z]), 1.0, 1.0)
        for u in range(self.n_nodes):
            if u in (self.O, self.Z):
                continue
            col = na + int(self.vis_of[u])
            row(in_arcs[u] + [col], [1.0] * len(in_arcs[u]) + [-1.0], 0.0, 0.0)
            row(out_arcs[u] + [col], [1.0] * len(out_arcs[u]) + [-1.0], 0.0, 0.0)
        # final occupancy of spots with an F node
        for q, f in self.f_node.items():
            a = na + int(self.vis_of[f])
            j = int(lay.occupant[q])
            if j < 0:
                if lay.fill[q]:
                    row([a], [1.0], 1.0, 1.0)
                continue
            v = na + j
            row([a, v], [1.0, -1.0], 0.0 if lay.fill[q] else -np.inf, 0.0)
        # a fill spot without an F node but with an occupant that may stay: the occupant must stay
        for q in np.flatnonzero(lay.fill).tolist():
            if q not in self.f_node:
                j = int(lay.occupant[q])
                if j >= 0:
                    row([na + j], [1.0], 0.0, 0.0)
        for c, (q, k) in enumerate(self.copies):
            b = na + int(self.vis_of[self.BIN[c]])
            j = int(lay.occupant[q])
            if j >= 0:
                row([b, na + j], [1.0, -1.0], -np.inf, 0.0)
            if k > 0:
                prev = na + int(self.vis_of[self.BIN[self.copy_index[(q, k - 1)]]])
                row([b, prev], [1.0, -1.0], -np.inf, 0.0)
        # the item leaving a buffer is the one that came in: per type, out to typed spots <= in of that type
        p = lay.problem
        item_type = [it.type for it in p.items]
        spot_type = [ph.type for ph in p.placeholders]
        for c, (q, _) in enumerate(self.copies):
            if spot_type[q] != "*":
                continue
            bout, bin_ = int(self.BOUT[c]), int(self.BIN[c])
            by_type_out: dict[str, list[int]] = {}
            for k in out_arcs[bout]:
                t = spot_type[int(self.spot[self.head[k]])]
                if t != "*":
                    by_type_out.setdefault(t, []).append(k)
            for t, outs in by_type_out.items():
                ins = [k for k in in_arcs[bin_] if item_type[int(self.tail[k])] == t]
                row(outs + ins, [1.0] * len(outs) + [-1.0] * len(ins), -np.inf, 0.0)
        self.rows = (rows_idx, rows_val, np.asarray(lo), np.asarray(hi))

    def _precedence_pairs(self) -> np.ndarray:
        """(k, 3) rows (X, Y, mode): X must come before Y when both are visited."""
        lay = self.layout
        out: list[tuple[int, int, int]] = []
        for q, f in self.f_node.items():
            j = int(lay.occupant[q])
            if j >= 0:
                out.append((j, f, IMPLIED))
        for c, (q, k) in enumerate(self.copies):
            j = int(lay.occupant[q])
            bin_, bout = int(self.BIN[c]), int(self.BOUT[c])
            if j >= 0 and k == 0:
                out.append((j, bin_, IMPLIED))
            out.append((bin_, bout, IMPLIED))
            nxt = self.copy_index.get((q, k + 1))
            if nxt is not None:
                out.append((bout, int(self.BIN[nxt]), IMPLIED))
            if q in self.f_node:
                out.append((bout, self.f_node[q], BOTH))
        return np.asarray(out, dtype=np.int64).reshape(-1, 3)

    def order_rows(self, first_col: int) -> tuple[list[list[int]], list[list[float]], np.ndarray, np.ndarray]:
        """Position rows over columns u (one per node, from `first_col`): u_w >= u_v + 1 on every used arc and
        u_Y >= u_X + 1 for every precedence pair when both are visited (big-M form, M = nodes + 1). An arc's row
        is lifted by its reverse arc where there is one, u_w - u_v >= 1 - M (1 - x_vw) + (M - 2) x_wv
        (Desrochers and Laporte, Oper. Res. Lett. 10(1), 1991): the same integer plans, a tighter LP."""
        big = float(self.n_nodes + 1)
        idx: list[list[int]] = []
        val: list[list[float]] = []
        lo: list[float] = []
        for k, (a, b) in enumerate(zip(self.tail.tolist(), self.head.tolist(), strict=True)):
            back = self.arc_index.get((b, a))
            if back is None:
                idx.append([first_col + b, first_col + a, k])
                val.append([1.0, -1.0, -big])
            else:  # lifted by the reverse arc: when w -> v is used, u_v = u_w + 1 exactly
                idx.append([first_col + b, first_col + a, k, back])
                val.append([1.0, -1.0, -big, 2.0 - big])
            lo.append(1.0 - big)
        na = self.n_arcs
        for a, b, mode in self.pairs.tolist():
            vb = na + int(self.vis_of[b])
            if mode == IMPLIED:
                idx.append([first_col + b, first_col + a, vb])
                val.append([1.0, -1.0, -big])
                lo.append(1.0 - big)
            else:
                va = na + int(self.vis_of[a])
                idx.append([first_col + b, first_col + a, vb, va])
                val.append([1.0, -1.0, -big, -big])
                lo.append(1.0 - 2 * big)
        return idx, val, np.asarray(lo), np.full(len(lo), np.inf)

    def passing_row(self) -> tuple[list[int], list[float], float, float] | None:
        """The row "some placeholder holds an item in passing" (at least one buffer copy visited), or None when
        the model has no copies: with it the model holds exactly the plans that pass an item through a spot."""
        if not self.copies:
            return None
        cols = [self.n_arcs + int(self.vis_of[u]) for u in self.BIN.tolist()]
        return cols, [1.0] * len(cols), 1.0, np.inf

    def cut_coefficients(self, cut: CutRow | ConflictRow | FlowCut) -> tuple[list[int], list[float], float, float]:
        """Column indices, values and the bounds (lower, upper) of a cut row."""
        if isinstance(cut, ConflictRow):
            return list(cut.arcs), [1.0] * len(cut.arcs), -np.inf, len(cut.arcs) - 1.0
        if isinstance(cut, FlowCut):
            return (list(cut.arcs) + [self.n_arcs + int(self.vis_of[cut.vis_node])], list(cut.coefs) + [-1.0],
                    0.0, np.inf)
        arcs = np.flatnonzero(cut.side[self.head] & ~cut.side[self.tail])
        idx = arcs.tolist()
        val = [1.0] * len(idx)
        for u in cut.vis_nodes:
            idx.append(self.n_arcs + int(self.vis_of[u]))
            val.append(-1.0)
        return idx, val, cut.rhs, np.inf

    def separate_conflicts(self, x: np.ndarray, tol: float = 1e-6, max_cuts: int = 200) -> list[ConflictRow]:
        """Violated conflict rows: a cycle of used arcs (weight 1 - x) and precedence pairs X -> Y (weight 0)
        lighter than 1 cannot be all used, since every visited X must come before its Y (shortest paths)."""
        from arrange.solver.flows import shortest_paths

        xa = x[: self.n_arcs]
        on = np.flatnonzero(xa > tol)
        if not len(on) or not len(self.pairs):
            return []
        eps = 1e-9  # a pair or a fully used arc weighs a little: among equal cycles the one of fewer arcs
        tails = np.concatenate([self.tail[on], self.pairs[:, 0]])
        heads = np.concatenate([self.head[on], self.pairs[:, 1]])
        weights = np.concatenate([np.maximum(1.0 - xa[on], eps), np.full(len(self.pairs), eps)])
        starts = sorted_unique(self.head[on])
        row_of = {int(v): k for k, v in enumerate(starts.tolist())}
        dist, pred = shortest_paths(self.n_nodes, tails, heads, weights, starts)
        out: list[ConflictRow] = []
        seen: set[tuple[int, ...]] = set()
        for k in on[np.argsort(-xa[on])].tolist():
            u, v = int(self.tail[k]), int(self.head[k])
            r = row_of[v]
            if not dist[r, u] + (1.0 - xa[k]) < 1.0 - tol:
                continue
            path = [u]
            while path[-1] != v:
                path.append(int(pred[r, path[-1]]))
            path.reverse()
            arcs = {k}
            for a, b in zip(path, path[1:], strict=False):
                kk = self.arc_index.get((a, b))
                if kk is not None and xa[kk] > tol:
                    arcs.add(kk)
            key = tuple(sorted(arcs))
            if key in seen or xa[list(key)].sum() <= len(key) - 1 + tol:
                continue
            seen.add(key)
            out.append(ConflictRow(key))
            if len(out) >= max_cuts:
                break
        return out

    # --- separation --------------------------------------------------------------------------------------
    def separate(self, x: np.ndarray, tol: float = 1e-6, max_cuts: int = 400) -> list[CutRow]:
        """Violated subtour and order cuts of the column vector x (arcs then visits), by max flow."""
        from arrange.solver.flows import max_flows

        na = self.n_arcs
        xa = x[:na]
        vis = x[na:]
        on = np.flatnonzero(xa > tol)
        node_vis = np.ones(self.n_nodes)
        inner = self.vis_of >= 0
        node_vis[inner] = vis[self.vis_of[inner]]
        src: list[int] = []
        dst: list[int] = []
        need: list[float] = []
        what: list[tuple[int, int, int]] = []  # (-1 subtour, or the pair's mode; X, Y)
        for u in np.flatnonzero(inner & (node_vis > tol)).tolist():
            src.append(self.O)
            dst.append(u)
            need.append(node_vis[u])
            what.append((-1, self.O, u))
        for a, b, mode in self.pairs.tolist():
            req = node_vis[b] if mode == IMPLIED else node_vis[a] + node_vis[b] - 1.0
            if req > tol:
                src.append(a)
                dst.append(b)
                need.append(req)
                what.append((mode, a, b))
        if not src:
            return []
        values, sides = max_flows(self.n_nodes, self.tail[on], self.head[on], xa[on], np.asarray(src),
                                  np.asarray(dst), np.asarray(need) + 1.0)
        cuts: list[CutRow] = []
        seen: set[bytes] = set()
        order = np.argsort(values - np.asarray(need))
        for k in order.tolist():
            if values[k] >= need[k] - tol:
                break
            mode, a, b = what[k]
            side = sides[k].copy()
            rhs_nodes: tuple[int, ...] = (b,)
            rhs = 0.0
            if mode >= 0:
                side[self.O] = True
                side[self.Z] = False
                if mode == BOTH:
                    rhs_nodes, rhs = (a, b), -1.0
            key = side.tobytes() + bytes(str(rhs_nodes), "ascii")
            if key in seen:
                continue
            seen.add(key)
            cuts.append(CutRow(side, rhs_nodes, rhs))
            if len(cuts) >= max_cuts:
                break
        return cuts

    # --- solutions -----------------------------------------------------------------------------------------
    def route(self, x: np.ndarray) -> list[int] | None:
        """The node sequence of an integer x from O to Z, or None when x is not one such path."""
        on = np.flatnonzero(x[: self.n_arcs] > 0.5)
        succ = {int(self.tail[k]): int(self.head[k]) for k in on}
        path = [self.O]
        while path[-1] != self.Z:
            nxt = succ.get(path[-1])
            if nxt is None or len(path) > self.n_nodes:
                return None
            path.append(nxt)
        if len(path) - 1 != len(on):
            return None
        return path

    def path_to_tour(self, path: list[int]) -> Tour:
        """The moves of a route: one per carry arc, the item in a buffer tracked from its arrival."""
        held: dict[int, int] = {}
        moves: list[Move] = []
        for a, b in zip(path, path[1:], strict=False):
            ka, kb = self.kind[a], self.kind[b]
            if ka == PICK and kb in (FINAL, BIN):
                moves.append(Move(a, int(self.spot[b])))
                if kb == BIN:
                    held[b - int(self.BIN[0])] = a
            elif ka == BOUT:
                c = a - int(self.BOUT[0])
                moves.append(Move(held[c], int(self.spot[b])))
        return tuple(moves)

    def tour_to_x(self, tour: Tour) -> np.ndarray | None:
        """The column vector of a tour, or None when the tour is outside the model (an item moved three
        times, a spot used in passing more often than its copies, an arc the model leaves out)."""
        count: dict[int, int] = {}
        for mv in tour:
            count[mv.item] = count.get(mv.item, 0) + 1
        if any(c > 2 for c in count.values()):
            return None
        seen: dict[int, int] = {}
        uses: dict[int, int] = {}
        in_copy: dict[int, int] = {}  # item -> copy node index it waits in
        nodes = [self.O]
        for mv in tour:
            i, q = mv.item, mv.placeholder
            k = seen.get(i, 0)
            seen[i] = k + 1
            if k == 0:
                nodes.append(int(self.P[i]))
            else:
                nodes.append(int(self.BOUT[in_copy[i]]))
            if count[i] == 2 and k == 0:
                use = uses.get(q, 0)
                uses[q] = use + 1
                c = self.copy_index.get((q, use))
                if c is None:
                    return None
                in_copy[i] = c
                nodes.append(int(self.BIN[c]))
            else:
                f = self.f_node.get(q)
                if f is None:
                    return None
                nodes.append(f)
        nodes.append(self.Z)
        x = np.zeros(self.n_arcs + self.n_vis)
        for a, b in zip(nodes, nodes[1:], strict=False):
            arc = self.arc_index.get((a, b))
            if arc is None:
                return None
            x[arc] = 1.0
        for u in nodes:
            if self.vis_of[u] >= 0:
                x[self.n_arcs + int(self.vis_of[u])] = 1.0
        return x
