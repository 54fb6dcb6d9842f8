"""The max-flow and shortest-path kernels against scipy's maximum flow and Dijkstra."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra, maximum_flow

from arrange.solver.flows import max_flows, shortest_paths


def _scipy_flow(n: int, tail: np.ndarray, head: np.ndarray, cap: np.ndarray, s: int, t: int) -> int:
    m = csr_matrix((cap.astype(np.int32), (tail, head)), shape=(n, n))
    m.sum_duplicates()
    return int(maximum_flow(m, s, t).flow_value)


def test_max_flows_match_scipy_and_their_cuts():
    """On random directed graphs every pair's flow equals scipy's, and the cut returned carries exactly it."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        n = int(rng.integers(3, 20))
        k = int(rng.integers(1, 60))
        tail, head = rng.integers(0, n, k), rng.integers(0, n, k)
        keep = tail != head
        tail, head = tail[keep], head[keep]
        cap = rng.integers(0, 5, len(tail)).astype(float)
        src = rng.integers(0, n, 6)
        dst = (src + rng.integers(1, n, 6)) % n
        values, sides = max_flows(n, tail, head, cap, src, dst, np.full(6, np.inf))
        for q in range(6):
            assert values[q] == _scipy_flow(n, tail, head, cap, int(src[q]), int(dst[q]))
            side = sides[q]
            assert side[dst[q]] and not side[src[q]]
            entering = cap[~side[tail] & side[head]].sum()
            assert entering == values[q]


def test_max_flows_stop_at_their_limit():
    """A pair whose flow reaches its limit stops there (the separation asks only whether a cut is violated)."""
    tail = np.array([0, 0, 1, 2])
    head = np.array([1, 2, 3, 3])
    cap = np.array([1.0, 1.0, 1.0, 1.0])
    values, _ = max_flows(4, tail, head, cap, np.array([0, 0]), np.array([3, 3]), np.array([1.0, 5.0]))
    assert values[0] >= 1.0 and values[1] == 2.0


def test_shortest_paths_match_scipy_and_their_predecessors_lie_on_them():
    """On random graphs with parallel arcs and zero weights the distances equal scipy's (parallel arcs: the
    lightest), and every node's predecessor lies on a shortest path; nodes out of reach read inf and -1."""
    rng = np.random.default_rng(11)
    for _ in range(300):
        n = int(rng.integers(1, 30))
        k = int(rng.integers(0, 120))
        tail, head = rng.integers(0, n, k), rng.integers(0, n, k)
        w = np.where(rng.random(k) < 0.2, 0.0, rng.random(k))
        lightest = np.full((n, n), np.inf)
        np.minimum.at(lightest, (tail, head), w)
        src = np.unique(rng.integers(0, n, 4))
        dist, pred = shortest_paths(n, tail, head, w, src)
        # scipy reads a stored 0 as no arc: give zero arcs a weight far below the tolerance
        dense = np.where(np.isfinite(lightest), np.maximum(lightest, 1e-300), 0.0)
        ref = dijkstra(csr_matrix(dense), directed=True, indices=src)
        assert np.allclose(np.where(np.isfinite(dist), dist, -1.0), np.where(np.isfinite(ref), ref, -1.0))
        for r, s in enumerate(src.tolist()):
            assert pred[r, s] == -1 and dist[r, s] == 0.0
            for v in range(n):
                if v != s and np.isfinite(dist[r, v]):
                    u = int(pred[r, v])
                    assert abs(dist[r, u] + lightest[u, v] - dist[r, v]) < 1e-12
                elif v != s:
                    assert pred[r, v] == -1


def test_shortest_paths_refuse_negative_weights():
    with pytest.raises(ValueError, match="non-negative"):
        shortest_paths(2, np.array([0]), np.array([1]), np.array([-1.0]), np.array([0]))
