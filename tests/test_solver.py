"""The solvers: exact methods against brute force and the reference optima, baselines, the checker."""

from __future__ import annotations

import glob
import math
from pathlib import Path

import numpy as np
import pytest

from arrange.datasets import author_csv, published
from arrange.problem import Item, Placeholder, Problem, load, load_author_all
from arrange.solver import (
    Move,
    PulpParams,
    ShakingParams,
    ShakingStats,
    SolveParams,
    SolverError,
    check,
    solve,
    tour_cost,
)
from arrange.solver.bruteforce import bruteforce_tour
from arrange.solver.check import InfeasibleTourError
from arrange.solver.greedy import greedy_tour
from arrange.solver.shaking import order_count


def random_tiny(rng: np.random.Generator) -> Problem:
    """A random tiny instance mixing types, spare placeholders and sections."""
    n = int(rng.integers(2, 6))
    k = int(rng.integers(1, 4))
    types = [f"t{int(t)}" for t in rng.integers(0, k, size=n)]
    n_sec = int(rng.integers(1, 4))
    sections = sorted(int(s) for s in rng.integers(0, n_sec, size=n))
    items = [Item(tuple(rng.uniform(-1, 1, 2)), t, s) for t, s in zip(types, sections, strict=True)]
    places = []
    for t in sorted(set(types)):
        for _ in range(types.count(t) + int(rng.integers(0, 3))):
            places.append(Placeholder(tuple(rng.uniform(-1, 1, 2)), t))
    rng.shuffle(places)  # type: ignore[arg-type]
    start = tuple(rng.uniform(-1, 1, 2))
    end = start if rng.random() < 0.5 else tuple(rng.uniform(-1, 1, 2))
    return Problem(tuple(items), tuple(places), start, end)


@pytest.mark.parametrize("method, count", [
    ("mip", 40), ("pulp", 10), ("shaking", 30),
    pytest.param("mip", 300, marks=pytest.mark.slow), pytest.param("pulp", 60, marks=pytest.mark.slow),
    pytest.param("shaking", 150, marks=pytest.mark.slow)])
def test_exact_methods_equal_bruteforce(method: str, count: int):
    """mip, pulp (CBC) and shaking find the brute-force optimum on random tiny mixed instances
    (the default run a sample, the slow run 300 / 60 / 150)."""
    rng = np.random.default_rng(20261213 + {"mip": 300, "pulp": 60, "shaking": 150}[method])
    for k in range(count):
        p = random_tiny(rng)
        _, best = bruteforce_tour(p)
        sol = solve(p, SolveParams(method=method, shaking=ShakingParams(prune=(k % 2 == 1))))
        assert sol.status == "optimal", (k, sol)
        assert sol.cost == pytest.approx(best, rel=1e-9, abs=1e-9), (k, p)
        assert check(p, sol.tour).feasible


def _reference_files(data_dir: Path) -> list[Path]:
    return sorted(Path(f) for f in glob.glob(str(data_dir / "typed" / "*" / "*.json"))) + sorted(
        Path(f) for f in glob.glob(str(data_dir / "timeframe46" / "*.json")))


def _one_of_each_kind(data_dir: Path) -> list[Path]:
    """The first instance of every reference set (tiny, packing, conveyor, chess, time-frame)."""
    return [data_dir / "typed" / "tiny" / "tiny_01.json", data_dir / "typed" / "packing" / "packing_01.json",
            data_dir / "typed" / "conveyor" / "conveyor_01.json", data_dir / "typed" / "chess" / "chess_01.json",
            data_dir / "timeframe46" / "tf46_01.json"]


def _assert_reference_optima(files: list[Path]) -> None:
    for f in files:
        p = load(f)
        ref = p.extras["reference"]["optimal_cost"]
        sol = solve(p)
        assert sol.status == "optimal", f
        assert sol.gap == 0.0 and sol.bound == sol.cost
        assert sol.cost == pytest.approx(ref, rel=1e-6), f


def test_mip_reproduces_a_reference_optimum_of_each_kind(data_dir: Path):
    """mip proves the reference optimum of one typed instance of each set and one time-frame instance."""
    _assert_reference_optima(_one_of_each_kind(data_dir))


@pytest.mark.slow
def test_mip_reproduces_every_reference_optimum(data_dir: Path):
    """mip proves the reference optimum of every typed and time-frame instance (1e-6 relative)."""
    files = _reference_files(data_dir)
    assert len(files) == 88 + 46
    _assert_reference_optima(files)


def test_pulp_cbc_agrees_on_typed_samples(data_dir: Path):
    """The PuLP backend with CBC proves the same optimum as mip on typed instances of every set."""
    for name in ["tiny/tiny_07", "packing/packing_02", "conveyor/conveyor_04", "chess/chess_03"]:
        p = load(data_dir / "typed" / f"{name}.json")
        sol = solve(p, SolveParams(method="pulp", pulp=PulpParams("CBC")))
        assert sol.status == "optimal"
        assert sol.cost == pytest.approx(p.extras["reference"]["optimal_cost"], rel=1e-6)


def test_pulp_highs_by_name(data_dir: Path):
    """The PuLP backend runs HiGHS when asked by name."""
    p = load(data_dir / "typed" / "tiny" / "tiny_12.json")
    sol = solve(p, SolveParams(method="pulp", pulp=PulpParams("HiGHS")))
    assert sol.status == "optimal"
    assert sol.cost == pytest.approx(p.extras["reference"]["optimal_cost"], rel=1e-6)


def test_pulp_unknown_solver(data_dir: Path):
    """An unknown PuLP solver name is refused with the names that exist."""
    p = load(data_dir / "typed" / "tiny" / "tiny_12.json")
    with pytest.raises(SolverError, match="does not know a solver named 'NOPE'"):
        solve(p, SolveParams(method="pulp", pulp=PulpParams("NOPE")))


def _published(suffix: str) -> dict[int, float]:
    return {e: c for e, (c, _) in published(suffix).items()}


@pytest.mark.parametrize("suffix, count", [("32_ic", 3), ("32_xq", 3),
                                           pytest.param("32_ic", 100, marks=pytest.mark.slow),
                                           pytest.param("32_xq", 100, marks=pytest.mark.slow)])
def test_mip_never_worse_than_published_32(suffix: str, count: int):
    """On the study's 32-pair sets mip is optimal and never above the published Gurobi cost (<= 1e-4 below);
    the first three of each set by default, all 100 in the slow run."""
    pub = _published(suffix)
    probs = load_author_all(author_csv(suffix))
    assert len(probs) == 100
    for e in sorted(probs)[:count]:
        p = probs[e]
        sol = solve(p)
        assert sol.status == "optimal", e
        assert sol.cost <= pub[e] * (1 + 1e-9), e
        assert sol.cost >= pub[e] * (1 - 1e-4), e


@pytest.mark.parametrize("step", [46, pytest.param(6, marks=pytest.mark.slow)])
def test_shaking_equals_mip_on_time_frames(data_dir: Path, step: int):
    """Pruned shaking finds the reference optimum of time-frame instances (one by default, every sixth in the
    slow run, all 46 in the benchmark)."""
    for f in sorted(glob.glob(str(data_dir / "timeframe46" / "*.json")))[::step]:
        p = load(f)
        sol = solve(p, SolveParams(method="shaking", shaking=ShakingParams(prune=True)))
        assert sol.cost == pytest.approx(p.extras["reference"]["optimal_cost"], rel=1e-9), f


def test_exhaustive_shaking_on_smallest_time_frame(data_dir: Path):
    """Exhaustive shaking enumerates every order (13,824) and finds the optimum."""
    p = load(data_dir / "timeframe46" / "tf46_02.json")
    assert order_count(p) == p.extras["reference"]["orderings"] == 13824
    sol = solve(p, SolveParams(method="shaking"))
    assert sol.stats == ShakingStats(13824, 13824)
    assert sol.cost == pytest.approx(p.extras["reference"]["optimal_cost"], rel=1e-9)


def test_shaking_refuses_too_many_orders(data_dir: Path):
    """32 chess pieces in one section have 32! orders: refused with the count and the way out."""
    p = load(data_dir / "typed" / "chess" / "chess_01.json")
    with pytest.raises(SolverError, match=r"exceed the limit of 2,000,000; raise it with --max-orders"):
        solve(p, SolveParams(method="shaking"))
    q = load(data_dir / "timeframe46" / "tf46_02.json")
    with pytest.raises(SolverError, match="13,824"):
        solve(q, SolveParams(method="shaking", shaking=ShakingParams(max_orders=1000)))


def test_greedy_reproduces_recorded_costs(data_dir: Path):
    """greedy gives the recorded greedy_cost of every typed and time-frame instance."""
    for f in _reference_files(data_dir):
        p = load(f)
        assert tour_cost(p, greedy_tour(p)) == pytest.approx(p.extras["reference"]["greedy_cost"], rel=1e-9), f


def test_time_limit_returns_feasible_with_gap(data_dir: Path):
    """A solve stopped by its time limit says feasible and returns its incumbent with a positive gap."""
    p = load_author_all(author_csv("300"))[1002]  # about 10 s to prove
    solve(load_author_all(author_csv("32_ic"))[1000])  # compiled kernels
    sol = solve(p, SolveParams(time_limit=1.0))
    assert sol.status == "feasible"
    assert check(p, sol.tour).feasible
    assert 0 < sol.gap < 1 and sol.bound < sol.cost
    assert "time limit" in sol.message


def test_check_catches_every_broken_rule():
    """The checker names each rule a tour breaks and recomputes costs from scratch."""
    p = Problem(
        (Item((1.0, 0.0), "a", 0), Item((2.0, 0.0), "b", 1)),
        (Placeholder((1.0, 1.0), "a"), Placeholder((2.0, 1.0), "b"), Placeholder((3.0, 1.0), "b")),
        (0.0, 0.0), (0.0, 0.0),
    )
    good = (Move(0, 0), Move(1, 2))
    assert check(p, good).cost == pytest.approx(1 + 1 + math.sqrt(2) + math.sqrt(2) + math.sqrt(10))
    cases = {
        (Move(0, 1), Move(1, 2)): "of type 'a' into placeholder 1 of type 'b'",
        (Move(1, 1), Move(0, 0)): "of section 0 after section 1",
        (Move(0, 0),): "items never moved: [1]",
        (Move(0, 0), Move(0, 0)): "moved twice",
        (Move(0, 0), Move(1, 5)): "placeholder 5 does not exist",
        (Move(0, 0), Move(7, 1)): "item 7 does not exist",
        (Move(0, 0), Move(1, -1)): "placeholder -1 does not exist",
        (Move(0, 1), Move(1, 1)): "used twice",
    }
    for tour, words in cases.items():
        res = check(p, tour)
        assert not res.feasible and any(words in e for e in res.errors), (tour, res.errors)
    with pytest.raises(InfeasibleTourError):
        tour_cost(p, (Move(0, 0),))


def test_solution_json_fields(data_dir: Path):
    """The JSON answer holds status, cost, bound, gap, seconds, method and the tour."""
    p = load(data_dir / "typed" / "tiny" / "tiny_01.json")
    d = solve(p).to_dict()
    assert set(d) >= {"status", "cost", "bound", "gap", "seconds", "method", "tour"}
    assert d["status"] == "optimal" and d["gap"] == 0.0 and len(d["tour"]) == p.n_items


def test_params_range_checks():
    """Bad parameters are refused by name."""
    for kw, words in [({"method": "x"}, "method"), ({"time_limit": -1}, "time_limit"), ({"rel_gap": 2}, "rel_gap"),
                      ({"threads": 0}, "threads"), ({"seed": -1}, "seed")]:
        with pytest.raises(ValueError, match=words):
            SolveParams(**kw)


def test_nested_params_are_checked_by_name():
    """Each method's own parameters refuse bad values by name, and SolveParams refuses a wrong kind."""
    from arrange.solver import BoundParams, BranchParams, HeuristicParams, LinkParams

    for make, words in [(lambda: ShakingParams(max_orders=0), "max_orders"), (lambda: PulpParams(""), "solver"),
                        (lambda: LinkParams(k=0), "k"), (lambda: BranchParams(rebuild_share=2.0), "rebuild_share"),
                        (lambda: HeuristicParams(or_len=0), "or_len"), (lambda: BoundParams(max_cuts=0), "max_cuts"),
                        (lambda: SolveParams(heuristic=BoundParams()), "heuristic")]:  # type: ignore[arg-type]
        with pytest.raises(ValueError, match=words):
            make()
