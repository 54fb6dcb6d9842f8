"""Tests of the peer models in benchmarks/peers.py (CP-SAT and SCIP; each skipped when its package is missing)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from arrange.problem import Item, Placeholder, Problem, load
from arrange.solver import SolveParams, check, solve

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "peers.py"
_spec = importlib.util.spec_from_file_location("peers", _PATH)
assert _spec is not None and _spec.loader is not None
peers = importlib.util.module_from_spec(_spec)
sys.modules["peers"] = peers
_spec.loader.exec_module(peers)

# tiny_12: 3 types, spare placeholders, 3 sections; tiny_26: 3 types with spares, one section;
# tiny_21: one type, one section, as many placeholders as items (SCIP takes the study's link model)
TINY = ("tiny_12", "tiny_26", "tiny_21")


def _tiny(data_dir: Path, name: str) -> Problem:
    return load(data_dir / "typed" / "tiny" / f"{name}.json")


@pytest.mark.parametrize("name", TINY)
def test_cpsat_reproduces_arrange_optimum(data_dir: Path, name: str):
    """CP-SAT (1 and 2 workers) proves arrange's optimum; its proven interval holds the optimum within 1e-7."""
    pytest.importorskip("ortools")
    p = _tiny(data_dir, name)
    want = solve(p, SolveParams(method="mip"))
    assert want.status == "optimal"
    for workers in (1, 2):
        got = peers.solve_cpsat(p, workers)
        assert got.proven, got.message
        assert check(p, got.tour).feasible
        assert got.cost == pytest.approx(want.cost, rel=1e-6)
        assert got.bound <= want.cost + 1e-12 and got.cost - got.bound <= peers.CERTIFY_TOL * got.cost


@pytest.mark.parametrize("name", TINY)
def test_scip_reproduces_arrange_optimum(data_dir: Path, name: str):
    """SCIP on the link model (one type, n = m) or the arc model proves arrange's optimum with a valid tour."""
    pytest.importorskip("pyscipopt")
    p = _tiny(data_dir, name)
    assert peers.link_model_applies(p) == (name == "tiny_21")
    want = solve(p, SolveParams(method="mip"))
    got = peers.solve_scip(p)
    assert got.proven, got.message
    assert check(p, got.tour).feasible
    assert got.cost == pytest.approx(want.cost, rel=1e-6)
    assert got.bound <= got.cost * (1 + 1e-9)


def test_peers_match_bruteforce_on_random_tiny_problems():
    """On random tiny problems (types, spares, sections, start and end apart) both peers match brute force."""
    pytest.importorskip("ortools")
    pytest.importorskip("pyscipopt")
    rng = np.random.default_rng(5)
    for k in range(8):
        n = int(rng.integers(2, 6))
        types = ["a", "b"][: 1 + k % 2]
        items = [Item(tuple(rng.random(2)), types[i % len(types)], int(rng.integers(0, 1 + k % 3)))
                 for i in range(n)]
        phs = [Placeholder(tuple(rng.random(2)), it.type) for it in items]
        phs += [Placeholder(tuple(rng.random(2)), types[0]) for _ in range(k % 2)]
        p = Problem.create(items, phs, (0.0, 0.0), tuple(rng.random(2)))
        want = solve(p, SolveParams(method="bruteforce")).cost
        assert peers.solve_cpsat(p).cost == pytest.approx(want, rel=1e-9)
        assert peers.solve_scip(p).cost == pytest.approx(want, rel=1e-9)


def test_arc_graph_respects_sections_and_types():
    """Placeholders split by section; carry arcs keep the type; empty arcs go to the same or the next section."""
    p = Problem.create([Item((0.1, 0.0), "a", 0), Item((0.2, 0.0), "a", 1), Item((0.3, 0.0), "b", 1)],
                       [Placeholder((0.0, 0.5), "a"), Placeholder((0.1, 0.5), "a"), Placeholder((0.2, 0.5), "b"),
                        Placeholder((0.3, 0.5), "c")], (0.0, 0.0))
    g = peers.arc_graph(p)
    assert g.n_nodes == 1 + 3 + 2 + 2 + 1  # depot, items, placeholders 0 and 1 in two sections, placeholder 2
    assert g.groups == ((4, 5), (6, 7), (8,)) and g.exact_one == (True, True, True)
    assert g.optional.tolist() == [False] * 4 + [True] * 4 + [False]
    for t, h in zip(g.tail.tolist(), g.head.tolist(), strict=True):
        if 1 <= t <= 3:  # carry
            assert p.items[t - 1].type == p.placeholders[g.place_of[h]].type
    assert sorted(h for t, h in zip(g.tail.tolist(), g.head.tolist(), strict=True) if t == 0) == [1]


def test_lazy_cuts_find_the_cycle_apart_from_the_depot():
    """A cycle apart from the path gets one cut over exactly the arcs (links) entering (crossing) it."""
    p = Problem.create([Item((0.1 * k, 0.0)) for k in range(3)], [Placeholder((0.1 * k, 0.5)) for k in range(3)],
                       (0.0, 0.0), (1.0, 0.0))
    g = peers.link_graph(p)
    n = 3
    # start - item 0 - place 0 - end, and the cycle item 1 - place 1 - item 2 - place 2 - item 1
    chosen = np.array([n * n + 0, 0, n * n + n + 0, 1 * n + 1, 2 * n + 1, 2 * n + 2, 1 * n + 2])
    cuts = peers.link_cuts(g, chosen)
    assert len(cuts) == 1 and cuts[0][1] == 2.0 and not set(cuts[0][0].tolist()) & set(chosen.tolist())
    assert peers.link_tour(g, chosen) is None
    path = np.array([n * n + 0, 0, 1 * n + 0, 1 * n + 1, 2 * n + 1, 2 * n + 2, n * n + n + 2])
    assert peers.link_cuts(g, path) == []
    assert [(m.item, m.placeholder) for m in peers.link_tour(g, path)] == [(0, 0), (1, 1), (2, 2)]
    ag = peers.arc_graph(p)
    arc = {(t, h): k for k, (t, h) in enumerate(zip(ag.tail.tolist(), ag.head.tolist(), strict=True))}
    cyc = [arc[(2, 5)], arc[(5, 3)], arc[(3, 6)], arc[(6, 2)]]
    sel = np.array([arc[(0, 1)], arc[(1, 4)], arc[(4, 0)], *cyc])
    (entering, rhs), = peers.arc_cuts(ag, sel)
    assert rhs == 1.0 and all(ag.head[k] in (2, 3, 5, 6) and ag.tail[k] not in (2, 3, 5, 6) for k in entering)
    assert peers.walk(ag, sel) is None


def test_missing_peer_skips_its_column(monkeypatch, capsys, tmp_path: Path):
    """A peer whose package is not installed is skipped with a message; the benchmark still runs and writes."""
    monkeypatch.setitem(peers.MODULE, "cpsat1", "no_such_solver_package")
    out = tmp_path / "peers.md"
    rc = peers.main(["--sets", "packing", "--limit", "1", "--fresh", "0", "--peers", "cpsat1", "--out", str(out)])
    assert rc == 0
    assert "no_such_solver_package is not installed" in capsys.readouterr().out
    text = out.read_text()
    assert "Skipped: CP-SAT, 1 worker" in text and "| packing | 1 |" in text
