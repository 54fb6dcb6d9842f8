"""Tests of the LP lower bound (`arrange.solver.bound`) and of `solve(..., method="heuristic")` with it."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from arrange.datasets import author_csv, published
from arrange.problem import Item, Placeholder, Problem, load, load_author_all
from arrange.solver import BoundParams, HeuristicStats, SolveParams, check, lp_bound, solve
from arrange.solver.bruteforce import bruteforce_tour
from arrange.solver.greedy import greedy_tour
from arrange.solver.heuristic import heuristic_tour
from arrange.solver.linklp import LinkGraph, LinkLP


@pytest.fixture(scope="module", autouse=True)
def _compiled() -> None:
    """Compile the local-search and min-cut kernels once (a fresh checkout compiles them on first use, which
    would otherwise eat into the time limits tested here)."""
    solve(uniform(30, 1), SolveParams(method="heuristic"))


def uniform(n: int, seed: int) -> Problem:
    """n items and n placeholders uniform in the unit square, start = end = (0, 0)."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 1.0, (2 * n, 2))
    return Problem.create([Item(tuple(v)) for v in xy[:n]], [Placeholder(tuple(v)) for v in xy[n:]], (0.0, 0.0))


def typed(rng: np.random.Generator, n: int, types: int, spare: int, sections: int) -> Problem:
    """A small instance with types, spare placeholders and sections."""
    names = [f"t{k}" for k in range(types)]
    items = [Item(tuple(rng.uniform(-1, 1, 2)), names[i % types], int(rng.integers(0, sections))) for i in range(n)]
    places = [Placeholder(tuple(rng.uniform(-1, 1, 2)), items[i].type) for i in range(n)]
    places += [Placeholder(tuple(rng.uniform(-1, 1, 2)), names[int(rng.integers(0, types))]) for _ in range(spare)]
    return Problem.create(items, places, tuple(rng.uniform(-1, 1, 2)), tuple(rng.uniform(-1, 1, 2)))


def author(data: Path, size: int) -> tuple[dict[int, Problem], dict[int, float]]:
    probs = load_author_all(author_csv(str(size)))
    best = {e: c for e, (c, _) in published(str(size)).items()}
    return probs, best


def test_link_bound_below_proven_optimum_and_close(data_dir: Path) -> None:
    """On 100-pair author instances the LP bound is at most the proven optimum and within 0.5 % of it."""
    probs, _ = author(data_dir, 100)
    for e in sorted(probs)[:2]:
        p = probs[e]
        opt = solve(p, SolveParams(method="mip"))
        assert opt.status == "optimal"
        lb = lp_bound(p, heuristic_tour(p))
        assert lb.model == "links" and lb.complete
        assert lb.bound <= opt.cost * (1 + 1e-9)
        assert lb.bound >= opt.cost * (1 - 0.005)


def test_early_stop_still_gives_a_valid_bound(data_dir: Path) -> None:
    """Stopped after a few LP rounds, the Lagrangian bound of the last duals is still below the optimum."""
    probs, best = author(data_dir, 100)
    e = sorted(probs)[3]
    lb = lp_bound(probs[e], None, params=BoundParams(max_rounds=3))
    assert not lb.complete and lb.rounds == 3
    assert math.isfinite(lb.bound)
    assert lb.bound <= best[e] * (1 + 1e-9)


def test_arc_bound_below_brute_force_on_typed_spare_sectioned() -> None:
    """For types, spare placeholders and sections the arc-model LP bound never exceeds the brute-force optimum."""
    rng = np.random.default_rng(77)
    for _ in range(12):
        n = int(rng.integers(2, 6))
        p = typed(rng, n, int(rng.integers(1, 3)), int(rng.integers(0, 3)), int(rng.integers(1, 3)))
        _, best = bruteforce_tour(p)
        lb = lp_bound(p)
        if p.is_single_type and len(p.sections) == 1 and p.n_items == p.n_placeholders:
            assert lb.model == "links"
        else:
            assert lb.model == "arcs"
        assert lb.bound <= best + 1e-9


def test_arc_bound_below_reference_optima(data_dir: Path) -> None:
    """On chess and time-frame reference sets the arc-model bound is at most the published exact optimum."""
    files = (sorted((data_dir / "typed" / "chess").glob("*.json"))[:1]
             + sorted((data_dir / "timeframe46").glob("*.json"))[:1])
    for f in files:
        p = load(f)
        ref = p.extras["reference"]["optimal_cost"]
        lb = lp_bound(p)
        assert lb.model == "arcs"
        assert lb.bound <= ref * (1 + 1e-9)
        assert lb.bound >= 0.95 * ref


def test_sparse_pricing_matches_dense_reduced_costs() -> None:
    """The optimistic-filter pricing finds exactly the links of negative reduced cost of a dense computation, and
    the full pricing gives every link's reduced cost and the same bound."""
    p = uniform(60, 5)
    g = LinkGraph(p)
    lp = LinkLP(g, SolveParams(), np.union1d(g.candidates(3), g.tour_links(greedy_tour(p))))
    for _ in range(6):  # a few cut rounds so that cut duals are present
        lp.h.run()
        sets = g.separate(lp.cols, lp.x(), 50)
        if not sets:
            break
        lp.add_cuts(sets)
    lp.h.run()
    dual = lp.duals()
    pricing = lp.price(dual)
    nn = g.n_nodes
    pi, mu = dual[:nn], np.maximum(dual[nn:], 0.0)
    assert lp.n_cuts > 0 and mu.max() > 0
    dense = g.cost - pi[g.u] - pi[g.v] - mu @ (lp.masks[:, g.u] != lp.masks[:, g.v])
    want = np.flatnonzero(dense < 0)
    assert np.array_equal(np.sort(pricing.ids), want)
    np.testing.assert_allclose(pricing.rc[np.argsort(pricing.ids)], dense[want], atol=1e-9)
    lagr = float(pi @ g.rhs + mu @ lp.cut_lo) + float(np.minimum(dense, 0).sum())
    assert pricing.value == pytest.approx(lagr, abs=1e-9)
    assert pricing.value <= float(lp.h.getInfo().objective_function_value) + 1e-7
    full = lp.price(dual, full=True)
    assert np.array_equal(full.ids, np.arange(g.n_links))
    np.testing.assert_allclose(full.rc, dense, atol=1e-9)
    assert full.value == pytest.approx(lagr, abs=1e-9)
    # over the LP's own columns the exact reduced costs from the matrix agree with the pricing's
    value, rc = lp.lagrangian(np.zeros(len(lp.cols)), np.ones(len(lp.cols)))
    np.testing.assert_allclose(rc, dense[lp.cols], atol=1e-9)
    assert value <= float(lp.h.getInfo().objective_function_value) + 1e-7


def test_heuristic_method_on_300_generated_pairs_reports_bound_and_gap() -> None:
    """At 300 generated pairs the heuristic answer has a bound below its cost, a finite gap and a checked tour."""
    p = uniform(300, 300)
    sol = solve(p, SolveParams(method="heuristic", time_limit=4.0))
    res = check(p, sol.tour)
    assert res.feasible, res.errors
    assert sol.cost == pytest.approx(res.cost, rel=1e-12)
    assert sol.status == "feasible"
    assert sol.bound < sol.cost
    assert 0.0 < sol.gap < 0.01
    assert "LP bound" in sol.message
    assert isinstance(sol.stats, HeuristicStats)
    assert sol.stats.search.seconds > 0 and sol.stats.bound.seconds > 0
    assert sol.to_dict()["gap"] is not None


def test_time_limit_caps_tour_and_bound() -> None:
    """A short time limit on 400 pairs stops early (feasible, not proven) with a valid (finite, below cost) bound."""
    p = uniform(400, 2)
    sol = solve(p, SolveParams(method="heuristic", time_limit=1.5))
    assert sol.status == "feasible" and 0 < sol.gap < 1
    assert check(p, sol.tour).feasible
    assert math.isfinite(sol.bound) and sol.bound < sol.cost


def test_proven_when_bound_meets_cost() -> None:
    """On a tiny instance the heuristic's tour is optimal and the LP meets it: status optimal, gap 0."""
    p = Problem.create([Item((1.0, 0.0)), Item((2.0, 0.0))], [Placeholder((1.5, 0.0)), Placeholder((2.5, 0.0))],
                       (0.0, 0.0))
    sol = solve(p, SolveParams(method="heuristic"))
    assert sol.status == "optimal"
    assert sol.gap == 0.0
    assert sol.bound == sol.cost


def test_bad_inputs_are_named() -> None:
    """Bad parameters and an infeasible tour are refused by name."""
    with pytest.raises(ValueError, match="price_every"):
        BoundParams(price_every=0)
    with pytest.raises(ValueError, match="k"):
        BoundParams(k=0)
    p = uniform(5, 1)
    bad = (greedy_tour(p)[0],) * 5
    with pytest.raises(ValueError, match="tour"):
        lp_bound(p, bad)


def test_past_deadline_falls_back_to_the_simple_bound() -> None:
    """With no time left the bound is the simple one, labelled so, and still below the optimum."""
    p = uniform(30, 3)
    lb = lp_bound(p, deadline=time.perf_counter())
    assert lb.model == "simple" and lb.rounds == 0 and not lb.complete
    opt = solve(p, SolveParams(method="mip"))
    assert opt.status == "optimal"
    assert lb.bound <= opt.cost + 1e-9


def test_exact_dual_bound_matches_the_lp_optimum_on_random_lps() -> None:
    """The bound recomputed from HiGHS's duals (`highs.ColumnMatrix`) equals the LP optimum (to the LP
    tolerances), never above it, on rows of every kind (<=, >=, =); and stays valid under other duals."""
    import highspy

    from arrange.solver.highs import ColumnMatrix, new_highs

    rng = np.random.default_rng(11)
    solved = 0
    for _ in range(30):
        n, m = int(rng.integers(3, 25)), int(rng.integers(1, 12))
        h = new_highs()
        cost = rng.uniform(-1.0, 1.0, n)
        h.addVars(n, np.zeros(n), np.ones(n))
        h.changeColsCost(n, np.arange(n, dtype=np.int32), cost)
        matrix = ColumnMatrix()
        matrix.add(cost=cost)
        for r in range(m):
            idx = np.sort(rng.choice(n, int(rng.integers(1, n + 1)), replace=False)).astype(np.int32)
            coef = rng.uniform(-1.0, 1.0, len(idx))
            kind, rhs = int(rng.integers(3)), float(rng.uniform(-0.5, 0.5))
            lo = rhs if kind in (0, 2) else -highspy.kHighsInf
            hi = rhs if kind in (1, 2) else highspy.kHighsInf
            h.addRow(lo, hi, len(idx), idx, coef)
            matrix.add(lower=np.array([lo]), upper=np.array([hi]), rows=np.full(len(idx), r), cols=idx, values=coef)
        h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            continue
        obj = h.getInfo().objective_function_value
        y = np.asarray(h.getSolution().row_dual)
        value, rc = matrix.bound(y, np.zeros(n), np.ones(n))
        assert value == pytest.approx(obj, abs=1e-6)
        assert value <= obj + 1e-6
        np.testing.assert_allclose(rc, np.asarray(h.getSolution().col_dual), atol=1e-7)
        assert matrix.bound(y + rng.normal(0.0, 0.3, m), np.zeros(n), np.ones(n))[0] <= obj + 1e-6
        solved += 1
    assert solved >= 10
