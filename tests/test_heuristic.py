"""Tests of the iterated local search (`arrange.solver.heuristic`) and its kernels."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from arrange.datasets import author_csv, published
from arrange.problem import Item, Placeholder, Problem, load, load_author_all
from arrange.solver import HeuristicParams, HeuristicStats, SolveParams, heuristic_tour, solve
from arrange.solver.bruteforce import bruteforce_tour
from arrange.solver.check import check
from arrange.solver.greedy import greedy_tour
from arrange.solver.heuristic import start_tour
from arrange.solver.localsearch import Engine, seq_cost
from arrange.solver.types import Move


def random_problem(rng: np.random.Generator, n: int, types: int, spare: int, sections: int, dim: int = 2) -> Problem:
    """A random instance: `types` item classes, `spare` extra placeholders, items spread over `sections`."""
    names = [f"t{k}" for k in range(types)]
    items = [
        Item(tuple(rng.uniform(-1, 1, dim)), names[i % types], int(rng.integers(0, sections))) for i in range(n)
    ]
    places = [Placeholder(tuple(rng.uniform(-1, 1, dim)), items[i].type) for i in range(n)]
    places += [Placeholder(tuple(rng.uniform(-1, 1, dim)), names[int(rng.integers(0, types))]) for _ in range(spare)]
    order = rng.permutation(len(places))
    return Problem(
        tuple(items), tuple(places[k] for k in order), tuple(rng.uniform(-1, 1, dim)), tuple(rng.uniform(-1, 1, dim))
    )


def variants(seed: int, count: int, n_lo: int, n_hi: int) -> list[Problem]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(n_lo, n_hi + 1))
        types, spare, sections = (int(v) for v in rng.integers([1, 0, 1], [4, 4, 4]))
        out.append(random_problem(rng, n, types, spare, sections, int(rng.choice([2, 3]))))
    return out


FAST = HeuristicParams(min_rounds=200, rounds_scale=200)


@pytest.mark.parametrize("k", range(40))
def test_feasible_and_not_worse_than_greedy_on_random_variants(k: int) -> None:
    """Tours on random typed/spare/sectioned instances pass the checker and never lose to greedy."""
    (p,) = variants(1000 + k, 1, 1, 60)
    tour = heuristic_tour(p, seed=k, params=FAST)
    res = check(p, tour)
    assert res.feasible, res.errors
    assert res.cost <= check(p, greedy_tour(p)).cost + 1e-9


@pytest.mark.parametrize("n", [1, 2, 7, 50])
def test_fast_start_is_the_greedy_tour(n: int) -> None:
    """The compiled start for one type and one section follows greedy's rule: the same tour."""
    p = random_problem(np.random.default_rng(300 + n), n, 1, 0, 1)
    assert start_tour(p) == greedy_tour(p)


@pytest.mark.parametrize("k", range(8))
def test_fast_start_breaks_ties_like_greedy(k: int) -> None:
    """On a coarse grid (many equal distances) and with spare placeholders the compiled start picks greedy's tour."""
    rng = np.random.default_rng(400 + k)
    n = int(rng.integers(1, 25))
    spare = int(rng.integers(0, 3))
    xy = rng.integers(0, 3, (2 * n + spare, 2)).astype(float)
    p = Problem(tuple(Item(tuple(v)) for v in xy[:n]), tuple(Placeholder(tuple(v)) for v in xy[n:]), (0.0, 0.0),
                (1.0, 1.0))
    assert start_tour(p) == greedy_tour(p)


def test_start_on_typed_problems_is_greedy() -> None:
    """With types, spares or sections the start is greedy's tour itself."""
    (p,) = variants(17, 1, 20, 20)
    assert start_tour(p) == greedy_tour(p)


@pytest.mark.parametrize("k", range(6))
def test_heuristic_method_passes_the_checker(k: int) -> None:
    """`solve(method="heuristic")` tours on random variants pass the independent checker; bound <= cost."""
    (p,) = variants(500 + k, 1, 5, 40)
    sol = solve(p, SolveParams(method="heuristic", seed=k))
    res = check(p, sol.tour)
    assert res.feasible, res.errors
    assert math.isclose(sol.cost, res.cost, rel_tol=1e-12)
    assert sol.bound <= sol.cost + 1e-9
    assert sol.status in ("feasible", "optimal")


def test_same_seed_same_tour() -> None:
    """The same seed gives the same tour; the run depends on nothing else."""
    (p,) = variants(7, 1, 40, 40)
    a = heuristic_tour(p, seed=3, params=FAST)
    b = heuristic_tour(p, seed=3, params=FAST)
    assert a == b


def test_seeds_drive_the_search() -> None:
    """Different seeds explore differently (the kick sequence comes from the seed)."""
    rng = np.random.default_rng(11)
    p = random_problem(rng, 80, 1, 0, 1)
    tours = {heuristic_tour(p, seed=s, params=HeuristicParams(rounds=300)) for s in range(4)}
    assert len(tours) > 1


def test_improves_greedy_substantially_on_single_type() -> None:
    """On a 100-pair single-type instance the search cuts greedy's length by more than 10 %."""
    rng = np.random.default_rng(5)
    p = random_problem(rng, 100, 1, 0, 1)
    cost = check(p, heuristic_tour(p, seed=0, params=FAST)).cost
    assert cost < 0.9 * check(p, greedy_tour(p)).cost


def test_near_optimal_on_tiny_random_instances() -> None:
    """Against brute force on tiny random variants: most optimal, none more than 5 % off."""
    probs = variants(2024, 40, 2, 6)
    gaps = []
    for k, p in enumerate(probs):
        _, best = bruteforce_tour(p)
        cost = check(p, heuristic_tour(p, seed=k)).cost
        assert cost >= best - 1e-9
        gaps.append(cost / best - 1)
    assert max(gaps) < 0.05
    assert sum(g < 1e-9 for g in gaps) >= 0.85 * len(gaps)


def test_single_item_and_no_freedom() -> None:
    """With one item the only choices are placeholders: the nearest detour wins."""
    p = Problem.create(
        [Item((1.0, 0.0))], [Placeholder((5.0, 5.0)), Placeholder((1.0, 1.0))], (0.0, 0.0), (0.0, 0.0)
    )
    assert heuristic_tour(p) == (Move(0, 1),)


def test_sections_are_respected_and_spares_used() -> None:
    """A handmade instance whose good tour needs a spare placeholder and section order."""
    items = [Item((1.0, 0.0), "a", 1), Item((-1.0, 0.0), "a", 0), Item((0.0, 2.0), "b", 0)]
    places = [Placeholder((9.0, 9.0), "a"), Placeholder((1.1, 0.0), "a"), Placeholder((-1.1, 0.0), "a"),
              Placeholder((0.0, 2.1), "b")]
    p = Problem.create(items, places, (0.0, 0.0))
    tour = heuristic_tour(p)
    res = check(p, tour)
    assert res.feasible, res.errors
    assert tour[-1].item == 0  # the section-1 item comes last
    assert {m.placeholder for m in tour} == {1, 2, 3}  # the far spare stays empty


def test_initial_tour_is_used_and_checked() -> None:
    """A given initial tour is the starting point; an infeasible one is refused."""
    (p,) = variants(3, 1, 10, 10)
    start = greedy_tour(p)
    tour = heuristic_tour(p, params=HeuristicParams(rounds=0), initial=start)
    assert check(p, tour).cost <= check(p, start).cost + 1e-12
    bad = (start[0],) * len(start)
    with pytest.raises(Exception, match="initial tour is infeasible"):
        heuristic_tour(p, initial=bad)


def test_time_limit_caps_a_long_run() -> None:
    """A huge round budget with a short time cap returns promptly with a feasible tour."""
    rng = np.random.default_rng(9)
    p = random_problem(rng, 200, 1, 0, 1)
    heuristic_tour(random_problem(rng, 20, 1, 0, 1))  # compiles the kernels in a fresh checkout, outside the cap
    sol = solve(p, SolveParams(method="heuristic", seed=1, time_limit=0.5,
                               heuristic=HeuristicParams(rounds=10**9, chunk=64)))
    assert isinstance(sol.stats, HeuristicStats)
    assert 0 < sol.stats.search.rounds < 10**9  # stopped by the cap, not by running out of rounds
    assert check(p, sol.tour).feasible
    assert math.isclose(sol.cost, check(p, sol.tour).cost)
    assert sol.status == "feasible"


@pytest.mark.parametrize(
    "kwargs",
    [{"rounds": -1}, {"neighbours": 0}, {"max_bridge": 0}, {"or_len": 0}, {"place_kicks": 1001}, {"chunk": 0},
     {"patience": 0}, {"min_rounds": -1}],
)
def test_bad_params_are_named(kwargs: dict[str, int]) -> None:
    """Out-of-range parameters raise an error naming the field."""
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        HeuristicParams(**kwargs)


def test_bad_seed_and_time_limit() -> None:
    """A negative seed or a non-positive time limit is refused by name."""
    (p,) = variants(4, 1, 3, 3)
    with pytest.raises(ValueError, match="seed"):
        heuristic_tour(p, seed=-1)
    with pytest.raises(ValueError, match="time_limit"):
        heuristic_tour(p, time_limit=0.0)


def test_engine_cost_bookkeeping_matches_checker() -> None:
    """The engine's running cost equals the recomputed cost after a descent and kicks."""
    rng = np.random.default_rng(12)
    p = random_problem(rng, 50, 3, 5, 2)
    eng = Engine(p, 8, 0)
    eng.set_tour(greedy_tour(p))
    eng.push_all()
    eng.descend(3)
    assert math.isclose(eng.cost, check(p, eng.tour()).cost, rel_tol=1e-9)
    eng.ils(100, 10, 3, 500, 0.0, 50, 2)
    assert math.isclose(eng.cost, seq_cost(eng.X, eng.seq), rel_tol=1e-9)
    assert check(p, eng.tour(eng.best)).feasible


def test_typed_reference_optima(data_dir: Path) -> None:
    """On the tiny, packing and time-frame reference sets the tours are within 1 % of the optimum, mostly at it."""
    files = sorted((data_dir / "typed" / "tiny").glob("*.json"))[:20]
    files += sorted((data_dir / "typed" / "packing").glob("*.json"))[:4]
    files += sorted((data_dir / "timeframe46").glob("*.json"))[:10]
    assert files
    gaps = []
    for f in files:
        p = load(f)
        ref = p.extras["reference"]["optimal_cost"]
        res = check(p, heuristic_tour(p, seed=0))
        assert res.feasible, res.errors
        assert res.cost >= ref * (1 - 1e-9)
        gaps.append(res.cost / ref - 1)
    assert max(gaps) < 0.01
    assert np.mean(gaps) < 0.001


def test_author_100_within_a_small_gap() -> None:
    """On three 100-pair instances of the earlier study the tours are within 0.5 % of the published optimum."""
    probs = load_author_all(author_csv("100"))
    best = {e: c for e, (c, _) in published("100").items()}
    for e in sorted(probs)[:3]:
        cost = check(probs[e], heuristic_tour(probs[e], seed=0)).cost
        assert cost >= best[e] * (1 - 1e-4)
        assert cost <= best[e] * 1.005


def test_plain_python_kernels_give_the_same_tour() -> None:
    """The kernels' .py sources run as plain Python (no Cython at all) and find the compiled kernels' tour."""
    here = str(Path(__file__).resolve().parent)
    code = (
        f"import sys; sys.path.insert(0, {here!r})\n"
        "from plain_kernels import use_plain_kernels; use_plain_kernels()\n"
        "import numpy as np\n"
        "from test_heuristic import random_problem\n"
        "from arrange.solver import localsearch\n"
        "from arrange.solver import HeuristicParams, heuristic_tour\n"
        "assert localsearch.__file__.endswith('.py') and not localsearch.COMPILED\n"
        "p = random_problem(np.random.default_rng(21), 12, 2, 2, 2)\n"
        "print([(m.item, m.placeholder) for m in heuristic_tour(p, seed=4, params=HeuristicParams(rounds=30))])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "not compiled" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    p = random_problem(np.random.default_rng(21), 12, 2, 2, 2)
    compiled = [(m.item, m.placeholder) for m in heuristic_tour(p, seed=4, params=HeuristicParams(rounds=30))]
    assert out.stdout.strip() == str(compiled)


@pytest.mark.slow
def test_two_thousand_pairs_gap_below_one_percent() -> None:
    """A generated 2,000-pair instance: `solve(method="heuristic")` returns a checked tour and an LP bound, gap below
    1 % (with a budget no load can exhaust: the time it takes is benchmarks/heuristic.md's business)."""
    rng = np.random.default_rng(2000)
    xy = rng.uniform(0, 1, (4000, 2))
    p = Problem.create([Item(tuple(v)) for v in xy[:2000]], [Placeholder(tuple(v)) for v in xy[2000:]], (0.0, 0.0))
    sol = solve(p, SolveParams(method="heuristic", time_limit=1200.0))
    assert sol.status == "feasible" and "LP bound" in sol.message
    assert check(p, sol.tour).feasible
    assert sol.cost < 0.8 * check(p, greedy_tour(p)).cost
    assert sol.bound < sol.cost
    assert sol.gap < 0.01
