"""The compiled pass over the rearrangement local search's neighbourhood against the same changes of cost
stated as whole-array arithmetic, and its plain-Python run against its compiled one."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from arrange.solver import movegains
from arrange.solver.movegains import neighbour_gains
from arrange.solver.rearrange.greedy import greedy_plan
from arrange.solver.rearrange.improve import GAIN, Sim, _end_moves, _kick
from arrange.solver.rearrange.layout import Layout
from arrange.solver.rearrange.samples import random_problems


def _dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2))


def _by_arrays(tail, head, place, may_end, fin, items, spots, loose, free, gain):  # type: ignore[no-untyped-def]
    """Each kind's changes over its whole (a, b) grid, the gaining ones kept in row-major order."""
    n = len(tail) - 1
    d = _dist(tail, head)  # d[u, v]: from move u-1's place point (u = 0: the start) to move v's pick point
    diag = np.diag(d)
    gains, rows = [], []

    def keep(delta, ok, kind, a, b, c=0):  # type: ignore[no-untyped-def]
        hit = ok & (delta < -gain)
        shape = delta.shape
        cols = [np.full(shape, kind), np.broadcast_to(a, shape), np.broadcast_to(b, shape), np.broadcast_to(c, shape)]
        gains.append(delta[hit])
        rows.append(np.stack([x[hit] for x in cols], axis=1).reshape(-1, 4))

    b = np.arange(n + 1)[None, :]
    for run in (1, 2, 3):
        if run >= n:
            break
        a = np.arange(n - run + 1)[:, None]
        delta = d[b, a] + d[a + run, b] - diag[b] - diag[a] - diag[a + run] + d[a, a + run]
        keep(delta, (b < a) | (b > a + run), 0, a, b, run)
    if n >= 2:
        r = np.zeros(n + 1)
        r[1:n] = d[np.arange(2, n + 1), np.arange(0, n - 1)]
        rsum = np.cumsum(r)
        dsum = np.concatenate([[0.0], np.cumsum(diag)])
        a, bb = np.arange(n)[:, None], np.arange(n)[None, :]
        old = dsum[np.minimum(bb + 2, n + 1)] - dsum[a]
        delta = d[a, bb] + d[a + 1, np.minimum(bb + 1, n)] + rsum[bb] - rsum[a] - old
        keep(delta, bb > a, 1, a, bb)
    pick, nxt = head[fin], head[fin + 1]
    carry = _dist(pick, place[spots])  # carry[x, y]: move x's item to move y's spot
    onward = _dist(place[spots], nxt)  # onward[x, y]: from move x's spot to the pick after move y
    cd, od = np.diag(carry), np.diag(onward)
    delta = carry + carry.T - cd[:, None] - cd[None, :] + onward.T - od[:, None] + onward - od[None, :]
    ok = may_end[items[:, None], spots[None, :]] & may_end[items[None, :], spots[:, None]]
    keep(delta, ok & np.triu(np.ones(ok.shape, dtype=bool), 1), 2, fin[:, None], fin[None, :])
    if len(loose) and len(free):
        to = place[free]
        delta = _dist(pick[loose], to) - cd[loose][:, None] + _dist(nxt[loose], to) - od[loose][:, None]
        keep(delta, may_end[items[loose][:, None], free[None, :]], 3, fin[loose][:, None], free[None, :])
    return np.concatenate(gains), np.concatenate(rows)


def _plans(count: int):  # type: ignore[no-untyped-def]
    """(sim, plan, arguments of neighbour_gains) for greedy plans of random tiny problems and their kicks."""
    rng = np.random.default_rng(5)
    for p in random_problems(3, count):
        lay = Layout(p)
        tour = greedy_plan(lay)
        if tour is None:
            continue
        sim = Sim(lay)
        plan = [(mv.item, mv.placeholder) for mv in tour]
        for _ in range(3):
            tail, head = sim.points(plan)
            yield (tail, head, sim.place_xy, sim.may_end, *_end_moves(sim, plan), GAIN)
            if len(plan) < 2:
                break
            plan = _kick(sim, plan, rng)


def test_the_pass_gives_the_whole_array_changes_bit_for_bit_in_their_order():
    kinds: set[int] = set()
    for args in _plans(150):
        g, rows = neighbour_gains(*args)
        g_ref, rows_ref = _by_arrays(*args)
        assert np.array_equal(g, g_ref) and np.array_equal(rows, rows_ref)
        kinds.update(rows[:, 0].tolist())
    assert kinds == {0, 1, 2, 3}  # the plans hold gaining neighbours of every kind


@pytest.fixture
def plain_movegains():
    """The kernel module run from its source (plain Python), beside the installed one."""
    source = Path(movegains.__file__).with_name("movegains.py")
    spec = importlib.util.spec_from_file_location("movegains_plain", source)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_plain_python_and_compiled_runs_agree(plain_movegains):
    for args in list(_plans(40)):
        g, rows = neighbour_gains(*args)
        g2, rows2 = plain_movegains.neighbour_gains(*args)
        assert np.array_equal(g, g2) and np.array_equal(rows, rows2)
