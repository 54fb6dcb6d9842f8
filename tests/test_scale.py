"""Tests of the link solver for one-type n = m problems and its min-cut kernel."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from arrange.datasets import author_csv, published
from arrange.problem import Item, Placeholder, Problem, load_author_all
from arrange.solver import BranchParams, LinkParams, LinkStats, SolveParams, check, solve
from arrange.solver.flows import components, source_min_cuts
from arrange.solver.linklp import LinkGraph, applies
from arrange.solver.links import solve_links
from arrange.solver.mip import solve_arc_model


def _random_problem(rng: np.random.Generator, n: int, same_end: bool) -> Problem:
    items = [Item(tuple(rng.random(2))) for _ in range(n)]
    places = [Placeholder(tuple(rng.random(2))) for _ in range(n)]
    start = tuple(rng.random(2))
    end = start if same_end else tuple(rng.random(2))
    return Problem.create(items, places, start, end)


def test_applies_only_to_one_type_one_section_n_equals_m():
    """The link model is used only where it is exact."""
    rng = np.random.default_rng(3)
    assert applies(_random_problem(rng, 3, True))
    spare = Problem.create([Item((0.1, 0.2))], [Placeholder((0.3, 0.1)), Placeholder((0.5, 0.5))], (0, 0))
    typed = Problem.create([Item((0.1, 0.2), "a"), Item((0.2, 0.2), "b")],
                           [Placeholder((0.3, 0.1), "a"), Placeholder((0.5, 0.5), "b")], (0, 0))
    sections = Problem.create([Item((0.1, 0.2), section=0), Item((0.2, 0.2), section=1)],
                              [Placeholder((0.3, 0.1)), Placeholder((0.5, 0.5))], (0, 0))
    assert not applies(spare) and not applies(typed) and not applies(sections)
    with pytest.raises(ValueError, match="link model"):
        LinkGraph(typed)


@pytest.mark.parametrize("warm", [True, False])
def test_mip_equals_bruteforce_on_tiny_one_type_problems(warm: bool):
    """The link solver (with and without a warm start) finds the brute-force optimum."""
    rng = np.random.default_rng(11 if warm else 12)
    for k in range(80):
        p = _random_problem(rng, int(rng.integers(1, 6)), same_end=bool(k % 2))
        got = solve(p, SolveParams(method="mip", warm_start=warm))
        ref = solve(p, SolveParams(method="bruteforce"))
        assert got.status == "optimal" and got.bound == got.cost
        assert got.cost == pytest.approx(ref.cost, rel=1e-9, abs=1e-12)
        assert check(p, got.tour).feasible


def test_link_and_arc_models_agree():
    """The link model and the arc model, both through the shared branch and cut, prove one optimum."""
    rng = np.random.default_rng(5)
    for _ in range(5):
        p = _random_problem(rng, 12, same_end=True)
        start = solve(p, SolveParams(method="greedy")).tour
        links = solve_links(p, SolveParams(), start, None)
        arcs = solve_arc_model(p, SolveParams(), start, None)
        assert links.proven and arcs.proven
        assert links.cost == pytest.approx(arcs.cost, rel=1e-9)


@pytest.mark.slow
def test_branching_and_lp_rebuilds_agree(data_dir: Path):
    """With and without LP rebuilds, the guided search, strong branching or reliable pseudo-costs, one optimum."""
    probs = load_author_all(author_csv("100"))
    pub = _published("100")
    for k in (1003, 1010):
        start = solve(probs[k], SolveParams(method="greedy")).tour
        costs = []
        for params in (SolveParams(), SolveParams(branch=BranchParams(strong_candidates=0)),
                       SolveParams(branch=BranchParams(rebuild_share=0.0), links=LinkParams(guided_rounds=0)),
                       SolveParams(branch=BranchParams(rebuild_share=1.0, reliability=0))):
            res = solve_links(probs[k], params, start, None)
            assert res.proven and res.bound == res.cost
            assert isinstance(res.stats, LinkStats) and res.stats.branch is not None
            assert check(probs[k], res.tour).cost == pytest.approx(res.cost, rel=1e-12)
            costs.append(res.cost)
        assert max(costs) - min(costs) <= 1e-9 * costs[0]
        assert costs[0] <= pub[k] * (1 + 1e-9)


def test_links_round_trip_a_tour():
    """A tour's links walk back to the same tour; a broken link set gives None."""
    rng = np.random.default_rng(7)
    p = _random_problem(rng, 6, same_end=False)
    g = LinkGraph(p)
    tour = solve(p, SolveParams(method="greedy")).tour
    ids = g.tour_links(tour)
    assert g.links_to_tour(ids) == tour
    assert float(g.cost[ids].sum()) == pytest.approx(check(p, tour).cost)
    assert g.links_to_tour(ids[:-1]) is None


def _brute_min_cut(n: int, edges: list[tuple[int, int, float]], s: int, t: int) -> float:
    best = np.inf
    others = [v for v in range(n) if v not in (s, t)]
    for r in range(len(others) + 1):
        for extra in itertools.combinations(others, r):
            side = {t, *extra}
            best = min(best, sum(w for a, b, w in edges if (a in side) != (b in side)))
    return best


def test_source_min_cuts_match_brute_force():
    """Every cut the kernel returns is a true minimum cut below the limit, and none below it is missed."""
    rng = np.random.default_rng(2)
    for _ in range(40):
        n = int(rng.integers(3, 8))
        edges = [(a, b, float(rng.choice([0.25, 0.5, 1.0]))) for a in range(n) for b in range(a + 1, n)
                 if rng.random() < 0.5]
        if not edges:
            continue
        u = np.array([a for a, _, _ in edges])
        v = np.array([b for _, b, _ in edges])
        w = np.array([c for _, _, c in edges])
        sides, values = source_min_cuts(n, u, v, w, 0, 1.0, 100)
        for side, val in zip(sides, values, strict=True):
            assert not side[0]
            cut = sum(c for a, b, c in edges if side[a] != side[b])
            assert cut == pytest.approx(val) and val < 1.0
        covered = np.zeros(n, dtype=bool)
        for side in sides:
            covered |= side
        for t in range(1, n):
            if not covered[t]:
                assert _brute_min_cut(n, edges, 0, t) >= 1.0 - 1e-9


def _published(tag: str) -> dict[int, float]:
    """Experiment number -> published cost."""
    return {e: c for e, (c, _) in published(tag).items()}


@pytest.mark.parametrize(("tag", "count"), [("32_ic", 1), ("100", 1), pytest.param("32_ic", 4, marks=pytest.mark.slow),
                                           pytest.param("32_xq", 4, marks=pytest.mark.slow),
                                           pytest.param("100", 3, marks=pytest.mark.slow)])
def test_author_optima_reproduced(data_dir: Path, tag: str, count: int):
    """The first instances of each author size are proven optimal, never above the published cost."""
    probs = load_author_all(author_csv(tag))
    pub = _published(tag)
    for k in sorted(probs)[:count]:
        sol = solve(probs[k], SolveParams(method="mip"))
        assert sol.status == "optimal" and sol.bound == sol.cost
        assert sol.cost <= pub[k] * (1 + 1e-9)
        assert sol.cost >= pub[k] * (1 - 1e-4)


def test_time_limit_on_200_reports_a_valid_bound(data_dir: Path):
    """A short time limit returns a feasible tour whose bound does not exceed its cost."""
    p = load_author_all(author_csv("200"))[1001]
    sol = solve(p, SolveParams(method="mip", time_limit=0.5))
    assert sol.status in ("optimal", "feasible")
    assert check(p, sol.tour).feasible
    assert sol.bound <= sol.cost + 1e-9


def test_cold_start_on_32_pairs_matches_warm_start(data_dir: Path):
    """Without a heuristic start (greedy links keep the first LP feasible) the same optimum is proven."""
    p = load_author_all(author_csv("32_ic"))[1003]
    warm = solve(p, SolveParams(method="mip"))
    cold = solve(p, SolveParams(method="mip", warm_start=False))
    assert warm.status == cold.status == "optimal"
    assert cold.cost == pytest.approx(warm.cost, rel=1e-9)


def test_relative_gap_is_honoured_and_reported(data_dir: Path):
    """With --gap the link branch and cut may stop early: its bound is then honest and within the gap."""
    p = load_author_all(author_csv("100"))[1010]
    exact = solve(p, SolveParams(method="mip"))
    loose = solve(p, SolveParams(method="mip", rel_gap=0.002))
    assert exact.status == "optimal"
    assert loose.status in ("optimal", "feasible")
    assert loose.bound <= exact.cost + 1e-9 <= loose.cost + 2e-9
    assert loose.cost - loose.bound <= 0.002 * loose.cost + 1e-9
    if loose.status == "feasible":
        assert "gap" in loose.message


def test_components_match_scipy():
    """The union-find parts equal scipy's connected components on random multigraphs (loops included)."""
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import connected_components

    rng = np.random.default_rng(3)
    for _ in range(100):
        n, m = int(rng.integers(1, 40)), int(rng.integers(0, 60))
        u, v = rng.integers(0, n, m), rng.integers(0, n, m)
        count, lab = components(n, u, v)
        ref_count, ref = connected_components(coo_array((np.ones(m), (u, v)), shape=(n, n)).tocsr(), directed=False)
        assert count == ref_count
        assert len(set(zip(lab.tolist(), ref.tolist(), strict=True))) == count
        assert lab.min() == 0 and lab.max() == count - 1


@pytest.mark.slow
def test_300_pairs_1085_not_misled_by_lp_tolerances(data_dir: Path):
    """300-pair instance 1085: HiGHS once stopped a node at a tour 6.5e-8 above the node's optimum; the exact
    Lagrangian node bounds branch on and reach the published cost (about a minute)."""
    p = load_author_all(author_csv("300"))[1085]
    sol = solve(p, SolveParams(method="mip"))
    assert sol.status == "optimal" and sol.bound == sol.cost
    assert sol.cost <= _published("300")[1085] * (1 + 1e-12)
