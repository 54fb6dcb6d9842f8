"""The symmetric link model of the one-type, one-section, n = m problem: its graph and its LP with HiGHS.

With one type, one section and as many placeholders as items, every link item-placeholder may serve as
a carry or as an empty move, so the tour is a Hamiltonian path start -> ... -> end on the bipartite
graph items x placeholders (plus start-item and placeholder-end links): a symmetric TSP once a virtual
link end-start closes it. Degree rows (2 at items and placeholders, 1 at start and end) and subtour cuts
x(delta(S)) >= 2 (>= 1 over real links when S holds the end) describe it; half the variables of the directed
arc model. The LP holds a growing set of link columns; pricing runs over all n*n links with the LP duals, and
every dual answer gives the Lagrangian bound

    pi . b + mu . lo + sum over all links of min(0, reduced cost),

valid for any duals (pi free on the degree rows, mu >= 0 on the cuts), so a bound holds at every round. The
cut term of a link (u, v) is sum_k mu_k [u, v on different sides of cut k] <= w(u) + w(v) with w the
mu-weighted membership: pricing for the links of negative reduced cost computes it exactly only where the
optimistic reduced cost c - pi_u - pi_v - w(u) - w(v) is negative, in chunks, which scales to millions of links.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arrange.problem import Problem
from arrange.solver.highs import INF, ColumnMatrix, new_highs
from arrange.solver.params import SolveParams
from arrange.solver.separation import min_cut_sets, support_parts
from arrange.solver.types import Move, Tour
from arrange.solver.unique import sorted_unique

VIOL = 1e-6  # a cut counts as violated when its left side is this far below its right side
CHUNK = 1 << 20  # links per vectorised pricing block (bounds the temporaries)
DENSE_NODES = 1 << 22  # full pricing forms the node x node cut-weight matrix up to this many entries


def applies(problem: Problem) -> bool:
    """True when the link model is exact: one type, one section, as many placeholders as items."""
    return problem.is_single_type and len(problem.sections) == 1 and problem.n_items == problem.n_placeholders


class LinkGraph:
    """All links of a problem as flat arrays. Nodes: items 0..n-1, placeholders n..2n-1, start 2n, end 2n+1.

    Link ids: item i - placeholder p is i*n + p, start - item i is n*n + i, placeholder p - end is n*n + n + p.
    """

    def __init__(self, problem: Problem) -> None:
        if not applies(problem):
            raise ValueError("link model: needs one type, one section and as many placeholders as items")
        n = problem.n_items
        self.problem = problem
        self.n = n
        self.n_nodes = 2 * n + 2
        self.s, self.e = 2 * n, 2 * n + 1
        items = np.arange(n)
        self.u = np.concatenate([np.repeat(items, n), np.full(n, self.s), n + items])
        self.v = np.concatenate([n + np.tile(items, n), items, np.full(n, self.e)])
        self.cost = np.concatenate([np.asarray(problem.d_item_place, dtype=float).ravel(),
                                    np.asarray(problem.d_start_item, dtype=float),
                                    np.asarray(problem.d_place_end, dtype=float)])
        self.n_links = len(self.cost)
        self.rhs = np.concatenate([np.full(2 * n, 2.0), [1.0, 1.0]])

    def candidates(self, k: int) -> np.ndarray:
        """Link ids of the k nearest placeholders of every item and k nearest items of every placeholder,
        plus every start and end link."""
        n = self.n
        d = np.asarray(self.problem.d_item_place)
        k = min(k, n)
        near_p = np.argpartition(d, k - 1, axis=1)[:, :k]
        near_i = np.argpartition(d, k - 1, axis=0)[:k, :]
        ids = np.concatenate([(np.arange(n)[:, None] * n + near_p).ravel(),
                              (near_i * n + np.arange(n)[None, :]).ravel(),
                              n * n + np.arange(2 * n)])
        return sorted_unique(ids)

    def tour_links(self, tour: Tour) -> np.ndarray:
        """Link ids used by a tour."""
        n = self.n
        ids = [n * n + tour[0].item]
        for k, mv in enumerate(tour):
            ids.append(mv.item * n + mv.placeholder)
            if k + 1 < len(tour):
                ids.append(tour[k + 1].item * n + mv.placeholder)
        ids.append(n * n + n + tour[-1].placeholder)
        return np.asarray(ids, dtype=np.int64)

    def links_to_tour(self, ids: np.ndarray) -> Tour | None:
        """Walk the chosen links from start to end; None when they are not one path through every node."""
        n = self.n
        if len(ids) != 2 * n + 1:
            return None
        nbr: list[list[int]] = [[] for _ in range(self.n_nodes)]
        for a, b in zip(self.u[ids].tolist(), self.v[ids].tolist(), strict=True):
            nbr[a].append(b)
            nbr[b].append(a)
        if len(nbr[self.s]) != 1 or len(nbr[self.e]) != 1:
            return None
        prev, node = self.s, nbr[self.s][0]
        moves: list[Move] = []
        seen = 0
        while node != self.e and seen <= self.n_nodes:
            seen += 1
            if len(nbr[node]) != 2:
                return None
            nxt = nbr[node][0] if nbr[node][1] == prev else nbr[node][1]
            if node < n:
                if not n <= nxt < 2 * n:
                    return None
                moves.append(Move(node, nxt - n))
            prev, node = node, nxt
        if node != self.e or len(moves) != n or len({m.item for m in moves}) != n:
            return None
        return tuple(moves)

    def separate(self, ids: np.ndarray, x: np.ndarray, max_cuts: int = 400, mincut: bool = True) -> list[np.ndarray]:
        """Node sets S (without start) whose subtour cut is violated by link values x on links ids: the parts
        of the support (with the virtual link end-start), else, with `mincut`, exact min cuts from the start."""
        on = x > 1e-9
        u = np.concatenate([self.u[ids[on]], [self.e]])
        v = np.concatenate([self.v[ids[on]], [self.s]])
        sets = support_parts(self.n_nodes, u, v, (self.s,))
        if sets or not mincut:
            return sets[:max_cuts]
        w = np.concatenate([x[on], [1.0]])
        return min_cut_sets(self.n_nodes, u, v, w, self.s, 2.0 - VIOL, max_cuts, shrink=True)


@dataclass(frozen=True)
class Pricing:
    """Reduced costs under one dual answer: `ids` of the links priced (all links, or those of negative reduced
    cost), their reduced costs `rc`, and the Lagrangian bound `value` of the duals."""

    ids: np.ndarray
    rc: np.ndarray
    value: float


class LinkLP:
    """The HiGHS model over a growing set of link columns, with degree rows and subtour cut rows x(delta(S)) >= 2
    (one node set S per row, without the start; the virtual link end-start crosses when S holds the end, so
    the right side drops to 1 then)."""

    def __init__(self, graph: LinkGraph, params: SolveParams, cols: np.ndarray) -> None:
        self.g = graph
        self.params = params
        self.h = new_highs(params)
        nn = graph.n_nodes
        self.h.addRows(nn, graph.rhs, graph.rhs, 0, np.zeros(nn, dtype=np.int32), np.zeros(0, dtype=np.int32),
                       np.zeros(0))
        self.cols = np.zeros(0, dtype=np.int64)
        self.pos = np.full(graph.n_links, -1, dtype=np.int64)
        self.masks = np.zeros((0, nn), dtype=bool)  # one node set per cut row, in row order
        self.cut_lo = np.zeros(0)
        self.matrix = ColumnMatrix()  # for exact reduced costs
        self.matrix.add(lower=graph.rhs, upper=graph.rhs)
        self.add_cols(cols)

    @property
    def n_cuts(self) -> int:
        return len(self.cut_lo)

    def add_cols(self, ids: np.ndarray) -> None:
        """Add links as columns, with their entries in the degree rows and every cut row they cross."""
        ids = sorted_unique(ids[self.pos[ids] < 0])
        if len(ids) == 0:
            return
        g = self.g
        u, v = g.u[ids], g.v[ids]
        nn, count = g.n_nodes, len(ids)
        col = [np.arange(count), np.arange(count)]
        row = [u, v]
        if self.n_cuts:
            k, j = np.nonzero(self.masks[:, u] != self.masks[:, v])
            col.append(j)
            row.append(nn + k)
        cc = np.concatenate(col)
        rr = np.concatenate(row)
        order = np.lexsort((rr, cc))
        cc, rr = cc[order], rr[order]
        starts = np.searchsorted(cc, np.arange(count)).astype(np.int32)
        self.h.addCols(count, g.cost[ids], np.zeros(count), np.ones(count), len(rr), starts, rr.astype(np.int32),
                       np.ones(len(rr)))
        first = len(self.cols)
        self.matrix.add(cost=g.cost[ids], rows=rr, cols=first + cc)
        self.pos[ids] = first + np.arange(count)
        self.cols = np.concatenate([self.cols, ids])

    def add_cuts(self, sets: list[np.ndarray] | np.ndarray) -> None:
        """Add the subtour cuts of the node sets `sets` (bool over nodes, without the start)."""
        if len(sets) == 0:
            return
        g = self.g
        masks = np.asarray(sets, dtype=bool)
        u, v = g.u[self.cols], g.v[self.cols]
        k, j = np.nonzero(masks[:, u] != masks[:, v])  # row-major: grouped by cut
        starts = np.searchsorted(k, np.arange(len(masks))).astype(np.int32)
        lo = 2.0 - (masks[:, g.s] != masks[:, g.e]).astype(float)
        self.h.addRows(len(masks), lo, np.full(len(masks), INF), len(j), starts, j.astype(np.int32), np.ones(len(j)))
        self.matrix.add(lower=lo, upper=np.full(len(masks), np.inf), rows=g.n_nodes + self.n_cuts + k, cols=j)
        self.masks = np.concatenate([self.masks, masks])
        self.cut_lo = np.concatenate([self.cut_lo, lo])

    def rebuilt(self, keep: np.ndarray) -> LinkLP:
        """A fresh LP over the links `keep` with every cut row of this one."""
        new = LinkLP(self.g, self.params, keep)
        new.add_cuts(self.masks)
        return new

    def x(self) -> np.ndarray:
        return np.asarray(self.h.getSolution().col_value)

    def separate(self, x: np.ndarray, integral: bool) -> list[np.ndarray]:
        """Violated cuts on the LP answer x (an integral answer has no violated min cut beyond its parts)."""
        return self.g.separate(self.cols, x, mincut=not integral)

    def tour(self, x: np.ndarray) -> Tour | None:
        """The tour of an integral LP answer; None when its links are not one path."""
        return self.g.links_to_tour(self.cols[x > 0.5])

    def duals(self) -> np.ndarray:
        """The row duals of the last LP answer (degree rows, then the cut rows present at that solve)."""
        return np.asarray(self.h.getSolution().row_dual, dtype=float)

    def lagrangian(self, lo: np.ndarray, hi: np.ndarray) -> tuple[float, np.ndarray]:
        """A lower bound on every tour within the column bounds lo..hi and the reduced costs it rests on, from
        the current row duals (`highs.lagrangian`: it does not inherit the LP solver's tolerances)."""
        y = self.duals()
        if len(y) != self.g.n_nodes + self.n_cuts:
            raise ValueError(f"lagrangian: expected {self.g.n_nodes + self.n_cuts} row duals, got {len(y)}")
        return self.matrix.bound(y, lo, hi)

    def price(self, dual: np.ndarray, full: bool = False) -> Pricing:
        """Reduced costs of the links under row duals `dual` (cut rows added after the duals were taken count
        with dual 0) and the Lagrangian bound of these duals: of every link with `full`, else only of the links
        of negative reduced cost (the optimistic filter of the module docstring)."""
        g = self.g
        nn = g.n_nodes
        pi = dual[:nn]
        mu = np.zeros(self.n_cuts)
        mu[: len(dual) - nn] = np.maximum(dual[nn:], 0.0)
        value = float(pi @ g.rhs) + float(mu @ self.cut_lo)
        act = np.flatnonzero(mu > 0.0)
        mk = self.masks[act]
        mu_a = mu[act]
        w = mu_a @ mk if len(act) else np.zeros(nn)
        dense = None
        if full and len(act) and nn * nn <= DENSE_NODES:
            # sum_k mu_k m_k(u) m_k(v) for every node pair; einsum, not BLAS: a threaded BLAS call on these
            # small matrices costs tens of ms on a busy machine
            fm = mk.astype(float)
            dense = np.einsum("ki,kj->ij", fm * mu_a[:, None], fm)
        ids_out: list[np.ndarray] = []
        rc_out: list[np.ndarray] = []
        for lo in range(0, g.n_links, CHUNK):
            hi = min(lo + CHUNK, g.n_links)
            u, v = g.u[lo:hi], g.v[lo:hi]
            base = g.cost[lo:hi] - pi[u] - pi[v]
            if not len(act):
                rc, cand = base, np.arange(hi - lo)
            elif dense is not None:
                rc, cand = base - (w[u] + w[v] - 2.0 * dense[u, v]), np.arange(hi - lo)
            else:
                cand = np.arange(hi - lo) if full else np.flatnonzero(base - w[u] - w[v] < 0.0)
                rc = base[cand]
                cu, cv = u[cand], v[cand]
                step = max(1, (1 << 24) // len(act))
                for a in range(0, len(cand), step):
                    b = min(a + step, len(cand))
                    rc[a:b] -= mu_a @ (mk[:, cu[a:b]] != mk[:, cv[a:b]])
            if not full:
                neg = rc < 0.0
                cand, rc = cand[neg], rc[neg]
            ids_out.append(lo + cand)
            rc_out.append(rc)
        ids = np.concatenate(ids_out) if ids_out else np.zeros(0, dtype=np.int64)
        rcs = np.concatenate(rc_out) if rc_out else np.zeros(0)
        return Pricing(ids, rcs, value + float(np.minimum(rcs, 0.0).sum()))

    def add_priced(self, pricing: Pricing, max_add: int) -> int:
        """Add the links of negative reduced cost not yet in the LP, the `max_add` most negative; their count."""
        new = (self.pos[pricing.ids] < 0) & (pricing.rc < -1e-9)
        ids, rc = pricing.ids[new], pricing.rc[new]
        if len(ids) > max_add:
            ids = ids[np.argsort(rc, kind="stable")[:max_add]]
        self.add_cols(ids)
        return len(ids)

