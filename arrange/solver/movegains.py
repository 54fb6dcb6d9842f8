"""The rearrangement local search's neighbourhood, priced in one pass: every relocated run, reversed run, exchange
of end spots and end move sent to a free spot whose change of cost (from the fixed pick and place points) is a
gain. The loops are compiled ahead of time with Cython at install (types in `movegains.pxd`), ordinary Python
otherwise. Each change is summed term by term in the order `rearrange.improve` states it, so compiled and plain
runs give the same gains bit for bit.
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
    from cython.cimports.libc.math import sqrt
else:
    from math import sqrt


def _hit(delta, gain, kind, a, b, c, g, rows, count) -> int:  # type: ignore[no-untyped-def]
    """Record the neighbour (kind, a, b, c) when its change `delta` is below -gain; the new count."""
    if delta < -gain:
        g[count] = delta
        rows[count, 0] = kind
        rows[count, 1] = a
        rows[count, 2] = b
        rows[count, 3] = c
        count += 1
    return count


def _gains_kernel(tail, head, d, place, may_end, fin, items, spots, loose, free, gain, g, rows) -> int:  # type: ignore[no-untyped-def]
    """Fill g and rows with the gaining neighbours, kinds in order 0 (runs of 1, 2, 3), 1, 2, 3, each row-major
    over its (a, b) grid; the count. d is scratch of shape (n+1, n+1)."""
    n1 = tail.shape[0]
    n = n1 - 1
    for u in range(n1):
        for v in range(n1):
            dx = tail[u, 0] - head[v, 0]
            dy = tail[u, 1] - head[v, 1]
            d[u, v] = sqrt(dx * dx + dy * dy)
    count = 0
    # 0: the run [a, a+run) moved before move b
    for run in range(1, 4):
        if run >= n:
            break
        for a in range(n - run + 1):
            for b in range(n1):
                if b < a or b > a + run:
                    delta = d[b, a] + d[a + run, b] - d[b, b] - d[a, a] - d[a + run, a + run] + d[a, a + run]
                    count = _hit(delta, gain, 0, a, b, run, g, rows, count)
    # 1: the run [a, b] reversed; rsum and dsum are running sums as numpy's cumsum forms them
    if n >= 2:
        rsum = np.zeros(n1)
        dsum = np.zeros(n1 + 1)
        for j in range(1, n1):
            rsum[j] = rsum[j - 1] + (d[j + 1, j - 1] if j < n else 0.0)
        for j in range(n1):
            dsum[j + 1] = dsum[j] + d[j, j]
        for a in range(n):
            for b in range(a + 1, n):
                old = dsum[min(b + 2, n1)] - dsum[a]
                delta = d[a, b] + d[a + 1, min(b + 1, n)] + rsum[b] - rsum[a] - old
                count = _hit(delta, gain, 1, a, b, 0, g, rows, count)
    # 2: the end spots of last moves x < y exchanged
    k = fin.shape[0]
    for x in range(k):
        for y in range(x + 1, k):
            if not (may_end[items[x], spots[y]] and may_end[items[y], spots[x]]):
                continue
            delta = (_d(head, fin[x], place, spots[y]) + _d(head, fin[y], place, spots[x])
                     - _d(head, fin[x], place, spots[x]) - _d(head, fin[y], place, spots[y])
                     + _d(head, fin[x] + 1, place, spots[y]) - _d(head, fin[x] + 1, place, spots[x])
                     + _d(head, fin[y] + 1, place, spots[x]) - _d(head, fin[y] + 1, place, spots[y]))
            count = _hit(delta, gain, 2, fin[x], fin[y], 0, g, rows, count)
    # 3: a last move off the fill spots sent to a free spot
    for x in range(loose.shape[0]):
        e = loose[x]
        for f in range(free.shape[0]):
            if not may_end[items[e], free[f]]:
                continue
            delta = (_d(head, fin[e], place, free[f]) - _d(head, fin[e], place, spots[e])
                     + _d(head, fin[e] + 1, place, free[f]) - _d(head, fin[e] + 1, place, spots[e]))
            count = _hit(delta, gain, 3, fin[e], free[f], 0, g, rows, count)
    return count


def _d(pts, i, place, q) -> float:  # type: ignore[no-untyped-def]
    """Distance from point i of pts to placeholder q."""
    dx = pts[i, 0] - place[q, 0]
    dy = pts[i, 1] - place[q, 1]
    return sqrt(dx * dx + dy * dy)


def neighbour_gains(tail: np.ndarray, head: np.ndarray, place: np.ndarray, may_end: np.ndarray, fin: np.ndarray,
                    items: np.ndarray, spots: np.ndarray, loose: np.ndarray, free: np.ndarray,
                    gain: float) -> tuple[np.ndarray, np.ndarray]:
    """Every neighbour whose change of cost is below -gain, in generation order: (changes, rows (kind, a, b, c)).

    tail, head: (n+1, 2) points (the start then each move's place point; each move's pick point then the end);
    fin: positions of the items' last moves (sorted), items and spots their items and placeholders; loose: the
    entries of fin not on a fill spot; free: placeholders nobody ends on that are not fill spots."""
    n1 = len(tail)
    k = len(fin)
    size = 3 * n1 * n1 + n1 * n1 + k * k + len(loose) * len(free) + 1
    g = np.empty(size)
    rows = np.empty((size, 4), dtype=np.int64)
    c = np.ascontiguousarray
    count = _gains_kernel(c(tail, dtype=float), c(head, dtype=float), np.empty((n1, n1)),
                          c(place, dtype=float), c(may_end, dtype=np.uint8), _ints(fin), _ints(items),
                          _ints(spots), _ints(loose), _ints(free), float(gain), g, rows)
    return g[:count], rows[:count]


def _ints(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.int64)


note(__name__, __file__, bool(cython.compiled))
