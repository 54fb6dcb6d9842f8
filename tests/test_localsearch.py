"""The local search's moves keep the running tour length equal to the tour's recomputed length."""

from __future__ import annotations

import importlib.util

import numpy as np

from arrange.solver import localsearch as compiled_or_plain


def _plain_module():
    """The kernel module as plain Python, whatever is installed (the compiled one hides cdef functions)."""
    spec = importlib.util.spec_from_file_location("plain_localsearch", compiled_or_plain.__file__.rsplit("/", 1)[0]
                                                  + "/localsearch.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_place_kick_keeps_the_running_length():
    """Re-choosing placeholders (swaps of neighbours included) never lets the running length drift."""
    ls = _plain_module()
    rng = np.random.default_rng(3)
    n = 6
    nodes = 2 + 2 * n  # start, end, items, placeholders
    X = np.zeros((nodes, 3))
    X[:, :2] = rng.random((nodes, 2))
    items = np.arange(2, 2 + n)
    places = np.arange(2 + n, 2 + 2 * n)
    seq = np.empty(2 * n + 2, dtype=np.int64)
    seq[0], seq[-1] = 0, 1
    seq[1:-1:2], seq[2:-1:2] = items, places
    pos = np.full(nodes, -1, dtype=np.int64)
    pos[seq] = np.arange(len(seq))
    tid = np.full(nodes, -1, dtype=np.int64)
    tid[places] = 0
    tplace, tstart = places.astype(np.int64), np.array([0, n], dtype=np.int64)
    st = np.zeros(ls.ST_SIZE, dtype=np.int64)
    st[ls.RNG] = 12345
    fc = np.array([ls.seq_cost(X, seq), 0.0])
    queue, inq = np.zeros(nodes, dtype=np.int64), np.zeros(nodes, dtype=bool)
    kicks = 0
    for _ in range(500):
        st[ls.QLEN] = 0
        inq[:] = False
        kicks += bool(ls.place_kick(seq, pos, X, tid, tplace, tstart, st, fc, queue, inq))
        assert abs(fc[0] - ls.seq_cost(X, seq)) < 1e-9
    assert kicks > 100
