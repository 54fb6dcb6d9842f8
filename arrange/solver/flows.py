"""Max flows and min cuts on small capacitated graphs, shortest paths, and connected parts.

Used to separate subtour cuts (from the start to every other node) and the rearrangement model's order cuts
(between given pairs): on an LP answer the flows are small, so each needs only a few augmenting paths
(breadth-first, Edmonds-Karp). Shortest paths (Dijkstra, binary heap) find the rearrangement model's conflict
rows. The kernels are plain loops over arrays, compiled ahead of time with Cython at
install (types in `flows.pxd`), ordinary Python otherwise (same results).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from arrange.solver.compiled import note

try:
    import cython
except ImportError:  # no Cython at run time: the plain-Python kernels
    cython = SimpleNamespace(compiled=False)  # type: ignore[assignment]

if cython.compiled:
    from cython.cimports.libc.math import INFINITY
else:
    import math

    INFINITY = math.inf


def _augment(indptr, head, rev, res, s, t, limit, parent, queue) -> float:  # type: ignore[no-untyped-def]
    """Push flow s -> t along shortest augmenting paths in the residual capacities `res` until it reaches
    `limit` or no path is left; the flow pushed. Below `limit`, parent[a] == -1 marks what s cannot reach."""
    flow = 0.0
    while True:
        parent[:] = -1
        parent[s] = -2
        queue[0] = s
        qh = 0
        qt = 1
        while qh < qt and parent[t] == -1:
            a = queue[qh]
            qh += 1
            for k in range(indptr[a], indptr[a + 1]):
                b = head[k]
                if parent[b] == -1 and res[k] > 1e-12:
                    parent[b] = k
                    queue[qt] = b
                    qt += 1
        if parent[t] == -1 or flow >= limit:
            return flow
        push = INFINITY
        b = t
        while b != s:
            k = parent[b]
            if res[k] < push:
                push = res[k]
            b = head[rev[k]]
        b = t
        while b != s:
            k = parent[b]
            res[k] -= push
            res[rev[k]] += push
            b = head[rev[k]]
        flow += push


def _cuts_kernel(n, indptr, head, rev, cap, src, limit, max_cuts, smallest, cover, sides, values, covered, res,  # type: ignore[no-untyped-def]
                 parent, queue) -> int:
    """Fill sides/values with the min cuts src -> t below `limit`, one max flow per sink; their count. A sink
    side is what the source cannot reach in the residual graph, or with `smallest` what reaches t there; with
    `cover`, the nodes of a side found are not tried as sinks again."""
    count = 0
    for t in range(n):
        if covered[t]:
            continue
        res[:] = cap
        flow = _augment(indptr, head, rev, res, src, t, limit, parent, queue)
        if flow < limit:
            if smallest:
                for a in range(n):
                    sides[count, a] = False
                sides[count, t] = True
                queue[0] = t
                qh = 0
                qt = 1
                while qh < qt:
                    b = queue[qh]
                    qh += 1
                    for k in range(indptr[b], indptr[b + 1]):
                        a = head[k]
                        # the arc a -> b is the reverse of b -> a
                        if not sides[count, a] and res[rev[k]] > 1e-12:
                            sides[count, a] = True
                            queue[qt] = a
                            qt += 1
            else:
                for a in range(n):
                    sides[count, a] = parent[a] == -1
            values[count] = flow
            if cover:
                for a in range(n):
                    if sides[count, a]:
                        covered[a] = True
            count += 1
            if count >= max_cuts:
                break
    return count


def _pairs_kernel(n, indptr, head, rev, cap, sources, sinks, limits, values, sides, res, parent, queue) -> None:  # type: ignore[no-untyped-def]
    """For each query k: the max flow sources[k] -> sinks[k] (stopped at limits[k]) into values[k], and below
    the limit the sink side of a min cut (what the source cannot reach) into sides[k]."""
    for q in range(len(sources)):
        res[:] = cap
        values[q] = _augment(indptr, head, rev, res, sources[q], sinks[q], limits[q], parent, queue)
        if values[q] < limits[q]:
            for a in range(n):
                sides[q, a] = parent[a] == -1


def _residual(n: int, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, ...]:
    """Arcs a -> b of capacity c, each with its reverse (parallel arcs merged), as sorted adjacency arrays:
    (indptr, head, rev, cap), rev[k] the position of arc k's reverse."""
    key = a * n + b
    uniq, inv = np.unique(key, return_inverse=True)
    cap = np.bincount(inv, weights=c, minlength=len(uniq)).astype(float)  # float even with no arc
    tail = uniq // n
    head = uniq % n
    rev = np.searchsorted(uniq, head * n + tail)
    indptr = np.searchsorted(tail, np.arange(n + 1)).astype(np.int64)
    return indptr, head.astype(np.int64), rev.astype(np.int64), cap


def max_flows(n: int, tail: np.ndarray, head: np.ndarray, cap: np.ndarray, sources: np.ndarray,
              sinks: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Directed max flows on arcs tail -> head, one per query k: the flow sources[k] -> sinks[k] (stopped once it
    reaches limits[k]) and, when below the limit, the sink side of a min cut (bool row over nodes)."""
    keep = tail != head
    m = int(keep.sum())
    a = np.concatenate([tail[keep], head[keep]]).astype(np.int64)
    b = np.concatenate([head[keep], tail[keep]]).astype(np.int64)
    indptr, hd, rev, c = _residual(n, a, b, np.concatenate([cap[keep], np.zeros(m)]).astype(float))
    q = len(sources)
    values = np.zeros(q)
    sides = np.zeros((q, n), dtype=np.bool_)
    _pairs_kernel(int(n), indptr, hd, rev, c, np.ascontiguousarray(sources, dtype=np.int64),
                  np.ascontiguousarray(sinks, dtype=np.int64), np.ascontiguousarray(limits, dtype=float), values,
                  sides, np.empty(len(c)), np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64))
    return values, sides


def source_min_cuts(n: int, u: np.ndarray, v: np.ndarray, w: np.ndarray, src: int, limit: float,
                    max_cuts: int, directed: bool = False, skip: np.ndarray | None = None,
                    smallest: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Sink sides (bool rows over nodes) of min cuts src -> t below `limit`, and their values: links u-v of
    capacity w, or arcs u -> v when `directed` (a cut's value is then what enters its sink side).

    The nodes marked in `skip` are not tried as sinks. A sink side is the largest one (what the source cannot
    reach), and nodes already on the sink side of a cut found are not tried again; with `smallest`, every sink
    is tried and its side is the smallest one (what reaches the sink in the residual graph).
    """
    if not (len(u) == len(v) == len(w)):
        raise ValueError("source_min_cuts: u, v and w must have the same length")
    keep = u != v
    a = np.concatenate([u[keep], v[keep]]).astype(np.int64)
    b = np.concatenate([v[keep], u[keep]]).astype(np.int64)
    c = np.concatenate([w[keep], np.zeros(int(keep.sum())) if directed else w[keep]]).astype(float)
    indptr, head, rev, cap = _residual(n, a, b, c)
    sides = np.zeros((max_cuts, n), dtype=np.bool_)
    values = np.zeros(max_cuts)
    covered = np.zeros(n, dtype=np.bool_) if skip is None else np.array(skip, dtype=np.bool_)
    covered[src] = True
    count = _cuts_kernel(n, indptr, head, rev, cap, int(src), float(limit), int(max_cuts), bool(smallest),
                         not smallest, sides, values, covered, np.empty(len(cap)), np.empty(n, dtype=np.int64),
                         np.empty(n, dtype=np.int64))
    return sides[:count], values[:count]


def _swap(hnode, hkey, pos, i, j) -> None:  # type: ignore[no-untyped-def]
    """Exchange heap entries i and j (pos[node] is the node's entry)."""
    hnode[i], hnode[j] = hnode[j], hnode[i]
    hkey[i], hkey[j] = hkey[j], hkey[i]
    pos[hnode[i]] = i
    pos[hnode[j]] = j


def _sift_up(hnode, hkey, pos, i) -> None:  # type: ignore[no-untyped-def]
    """Move heap entry i up to its place (min-heap on hkey)."""
    while i > 0:
        up = (i - 1) // 2
        if hkey[up] <= hkey[i]:
            return
        _swap(hnode, hkey, pos, up, i)
        i = up


def _sift_down(hnode, hkey, pos, i, size) -> None:  # type: ignore[no-untyped-def]
    """Move heap entry i down to its place among the first `size` entries."""
    while True:
        lo = 2 * i + 1
        if lo >= size:
            return
        if lo + 1 < size and hkey[lo + 1] < hkey[lo]:
            lo += 1
        if hkey[i] <= hkey[lo]:
            return
        _swap(hnode, hkey, pos, lo, i)
        i = lo


def _dijkstra_kernel(n, indptr, head, w, sources, dist, pred, hnode, hkey, pos) -> None:  # type: ignore[no-untyped-def]
    """For each source r: dist[r] and pred[r] (the node before each on a shortest path; -1: none) over arcs of
    non-negative weight, by Dijkstra with a binary heap."""
    for r in range(len(sources)):
        for a in range(n):
            dist[r, a] = INFINITY
            pred[r, a] = -1
            pos[a] = -1
        s = sources[r]
        dist[r, s] = 0.0
        hnode[0] = s
        hkey[0] = 0.0
        pos[s] = 0
        size = 1
        while size > 0:
            u = hnode[0]
            size -= 1
            pos[u] = -2  # settled
            if size > 0:
                hnode[0] = hnode[size]
                hkey[0] = hkey[size]
                pos[hnode[0]] = 0
                _sift_down(hnode, hkey, pos, 0, size)
            du = dist[r, u]
            for k in range(indptr[u], indptr[u + 1]):
                b = head[k]
                if pos[b] == -2:
                    continue
                nd = du + w[k]
                if nd < dist[r, b]:
                    dist[r, b] = nd
                    pred[r, b] = u
                    if pos[b] == -1:
                        hnode[size] = b
                        hkey[size] = nd
                        pos[b] = size
                        size += 1
                        _sift_up(hnode, hkey, pos, size - 1)
                    else:
                        hkey[pos[b]] = nd
                        _sift_up(hnode, hkey, pos, pos[b])


def shortest_paths(n: int, tail: np.ndarray, head: np.ndarray, weight: np.ndarray,
                   sources: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shortest paths from each of `sources` over the arcs tail -> head of non-negative `weight` (parallel arcs
    allowed): (dist, pred), one row per source; dist inf and pred -1 where a node is out of reach, pred -1 at
    the source."""
    if len(weight) and float(np.min(weight)) < 0.0:
        raise ValueError("shortest_paths: weights must be non-negative")
    order = np.lexsort((head, tail))
    t = np.asarray(tail, dtype=np.int64)[order]
    hd = np.ascontiguousarray(np.asarray(head, dtype=np.int64)[order])
    wt = np.ascontiguousarray(np.asarray(weight, dtype=float)[order])
    indptr = np.searchsorted(t, np.arange(n + 1)).astype(np.int64)
    src = np.ascontiguousarray(sources, dtype=np.int64)
    dist = np.empty((len(src), n))
    pred = np.empty((len(src), n), dtype=np.int64)
    _dijkstra_kernel(int(n), indptr, hd, wt, src, dist, pred, np.empty(n, dtype=np.int64), np.empty(n),
                     np.empty(n, dtype=np.int64))
    return dist, pred


def _label_kernel(n, u, v, parent, labels) -> int:  # type: ignore[no-untyped-def]
    """Union-find over the links u[k]-v[k]; labels numbered in order of each part's smallest node. The count."""
    for k in range(len(u)):
        a = u[k]
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        b = v[k]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a != b:
            if a < b:
                parent[b] = a
            else:
                parent[a] = b
    count = 0
    for a in range(n):
        r = a
        while parent[r] != r:
            r = parent[r]
        if labels[r] < 0:
            labels[r] = count
            count += 1
        labels[a] = labels[r]
    return count


def components(n: int, u: np.ndarray, v: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected parts of the graph on nodes 0..n-1 with links u[k]-v[k]: (count, label per node), labels
    numbered in order of each part's smallest node (union-find; faster than building a sparse matrix)."""
    labels = np.full(n, -1, dtype=np.int64)
    count = _label_kernel(int(n), np.ascontiguousarray(u, dtype=np.int64), np.ascontiguousarray(v, dtype=np.int64),
                          np.arange(n, dtype=np.int64), labels)
    return count, labels


note(__name__, __file__, bool(cython.compiled))
