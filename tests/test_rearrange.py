"""Rearrangement: the optional fields, the checker's rules, the solvers against the references and brute force."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from arrange.datasets import path
from arrange.problem import Item, Placeholder, Problem, ProblemError, dumps, from_dict, load, save
from arrange.solver import Move, SolveParams, SolverError, check, solve
from arrange.solver.rearrange.samples import random_problems

START = (0.25, 0.0)


def _tiny_files(data_dir: Path) -> list[Path]:
    return sorted((data_dir / "rearrange" / "tiny").glob("*.json"))


def _swap(buffers: int = 1, pick_cost: float = 0.1) -> Problem:
    """Two pieces on each other's squares and `buffers` free squares that must end empty."""
    phs = [Placeholder((0.30, -0.10), "wk", fill=True), Placeholder((0.30, -0.05), "wq", fill=True)]
    phs += [Placeholder((0.35, -0.10 + 0.05 * k), "*", keep_empty=True) for k in range(buffers)]
    items = [Item((0.30, -0.05), "wk", at=1), Item((0.30, -0.10), "wq", at=0)]
    return Problem(tuple(items), tuple(phs), START, START, "swap", pick_cost=pick_cost)


def _doc(**over: object) -> dict:
    d: dict = {"format": "arrange-problem/1", "start": [0.25, 0.0], "end": [0.25, 0.0], "pick_cost": 0.1,
               "items": [{"pos": [0.30, -0.175], "type": "wq", "at": 0},
                         {"pos": [0.35, -0.175], "type": "wk", "at": 1}],
               "placeholders": [{"pos": [0.30, -0.175], "type": "wk", "fill": True},
                                {"pos": [0.35, -0.175], "type": "wq", "fill": True},
                                {"pos": [0.40, -0.175], "type": "*", "keep_empty": True},
                                {"pos": [0.30, -0.30], "type": "*"}]}
    d.update(over)
    return d


# --- the problem's fields ------------------------------------------------------------------------------------

def test_design_example_loads_and_round_trips(tmp_path: Path):
    """The DESIGN.md example builds, and save/load keep at, fill, keep_empty, '*' and pick_cost."""
    p = from_dict(_doc(), "ex.json")
    assert p.is_rearrangement and p.pick_cost == 0.1 and p.items[0].at == 0
    assert p.placeholders[2].keep_empty and p.placeholders[0].fill and p.placeholders[3].type == "*"
    save(p, tmp_path / "p.json")
    q = load(tmp_path / "p.json")
    assert q == p and q.pick_cost == p.pick_cost
    assert json.loads(dumps(q))["items"][1]["at"] == 1


def test_old_files_keep_their_meaning():
    """A file without the new fields is no rearrangement problem and is written back without them."""
    d = {"format": "arrange-problem/1", "start": [0, 0], "items": [{"pos": [1, 0]}], "placeholders": [{"pos": [2, 0]}]}
    p = from_dict(d)
    assert not p.is_rearrangement and p.pick_cost == 0.0
    out = json.loads(dumps(p))
    assert "pick_cost" not in out and "at" not in out["items"][0] and "fill" not in out["placeholders"][0]


@pytest.mark.parametrize("over, words", [
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "at": 9}]}, "items[0].at: placeholder 9 is out of range 0..3"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "at": -1}]}, "items[0].at: placeholder -1 is out of range"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "at": 1.5}]}, "items[0].at: expected the index of a placeholder"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "at": "0"}]}, "items[0].at: expected the index"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "at": True}]}, "items[0].at: expected the index"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "at": 2}, {"pos": [0.4, 0.0], "type": "wk", "at": 2}]},
     "items[1].at: placeholder 2 already holds items[0]"),
    ({"pick_cost": -0.1}, "pick_cost: expected a non-negative finite number, got -0.1"),
    ({"pick_cost": float("nan")}, "pick_cost: expected a non-negative finite number, got nan"),
    ({"pick_cost": float("inf")}, "pick_cost: expected a non-negative finite number"),
    ({"pick_cost": "0.1"}, "pick_cost: expected a non-negative finite number, got '0.1'"),
    ({"placeholders": [{"pos": [0.3, 0.0], "type": "*", "fill": "yes"}, {"pos": [0.4, 0.0], "type": "*"}]},
     "placeholders[0].fill: expected true or false, got 'yes'"),
    ({"placeholders": [{"pos": [0.3, 0.0], "type": "*", "keep_empty": 1}, {"pos": [0.4, 0.0], "type": "*"}]},
     "placeholders[0].keep_empty: expected true or false, got 1"),
    ({"placeholders": [{"pos": [0.3, 0.0], "type": "*", "fill": True, "keep_empty": True},
                       {"pos": [0.4, 0.0], "type": "*"}]}, "placeholders[0]: 'fill' and 'keep_empty' are both true"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "at": 0, "section": 0},
                {"pos": [0.4, 0.0], "type": "wk", "section": 1}]},
     "items[1].section: 1 (other items are in section 0) is not supported together with items[0].at"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "section": 1}, {"pos": [0.4, 0.0], "type": "wk", "at": 2}]},
     "items[0].section: 1 (other items are in section 0) is not supported together with items[1].at"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq", "section": 2}, {"pos": [0.4, 0.0], "type": "wk", "section": 1}]},
     "items[0].section: 2 (other items are in section 1) is not supported together with placeholders[0].fill"),
    ({"items": [{"pos": [0.3, 0.0], "type": "*"}]}, "items[0].type: '*' is reserved"),
    ({"items": [{"pos": [0.3, 0.0], "type": "wq"}] * 3,
      "placeholders": [{"pos": [0.3, 0.0], "type": "wq"}, {"pos": [0.4, 0.0], "type": "*"},
                       {"pos": [0.5, 0.0], "type": "*", "keep_empty": True}]},
     "type 'wq' has 3 items but only 2 placeholders of type 'wq' or '*' where they may end"),
])
def test_bad_rearrangement_fields_are_named(over: dict, words: str):
    """Each bad field is refused with the file, the field and the value in the message."""
    with pytest.raises(ProblemError) as e:
        from_dict(_doc(**over), "bad.json")
    assert str(e.value).startswith("bad.json: ") and words in str(e.value), str(e.value)


def test_capacity_counts_star_placeholders():
    """Items of a type with too few own placeholders may end on '*' spots: the capacity check counts them."""
    p = from_dict(_doc(items=[{"pos": [0.3, 0.0], "type": "wq"}, {"pos": [0.4, 0.0], "type": "wq"}]))
    assert p.n_items == 2


def test_an_item_may_start_on_a_spot_of_another_type():
    """An item standing on another type's target is well-formed (a chess piece on a square it must leave)."""
    p = from_dict(_doc())
    assert p.items[0].type == "wq" and p.placeholders[0].type == "wk"


def test_more_fill_spots_than_items_is_infeasible_with_the_reason():
    """A well-formed problem whose fill spots cannot all be held answers infeasible and says why."""
    doc = _doc(placeholders=[{"pos": [0.30, -0.175], "type": "wk", "fill": True},
                             {"pos": [0.35, -0.175], "type": "wq", "fill": True},
                             {"pos": [0.45, -0.175], "type": "wq", "fill": True},
                             {"pos": [0.30, -0.30], "type": "*"}])
    sol = solve(from_dict(doc), SolveParams(method="mip"))
    assert sol.status == "infeasible" and "3 fill placeholders but only 2 items" in sol.message


@pytest.mark.parametrize("method", ["mip", "heuristic", "greedy", "bruteforce"])
def test_nothing_to_move_is_proven_by_every_method(data_dir: Path, method: str):
    """A board where every item may stay: the empty plan meets the bound every plan meets, so each method
    answers `optimal` with gap 0 (the greedy and the heuristic said `feasible` with no gap before)."""
    ref = [f for f in sorted((data_dir / "rearrange" / "tiny").glob("*.json"))
           if json.loads(f.read_text()).get("reference", {}).get("moves") == 0]
    assert ref, "the references hold instances that need no move"
    sol = solve(load(ref[0]), SolveParams(method=method))
    assert sol.tour == () and sol.status == "optimal" and sol.cost == 0.0
    assert sol.to_dict()["gap"] == 0.0 and sol.to_dict()["bound"] == 0.0


# --- the checker -------------------------------------------------------------------------------------------

def test_checker_accepts_a_plan_and_counts_pick_cost():
    """The buffer plan of a swap is feasible; its cost is every leg plus pick_cost per move."""
    p = _swap()
    tour = (Move(0, 2), Move(1, 1), Move(0, 0))
    v = check(p, tour)
    pts = [START, (0.30, -0.05), (0.35, -0.10), (0.30, -0.10), (0.30, -0.05), (0.35, -0.10), (0.30, -0.10), START]
    legs = sum(math.dist(a, b) for a, b in zip(pts, pts[1:], strict=False))
    assert v.feasible and v.cost == pytest.approx(legs + 3 * 0.1)


@pytest.mark.parametrize("tour, words", [
    ((Move(1, 1),), "onto placeholder 1, which is occupied by item 0"),
    ((Move(0, 2), Move(0, 1)), "item 0 of type 'wk' onto placeholder 1 of type 'wq'"),
    ((Move(0, 2), Move(1, 1)), "keep_empty placeholder 2 is left holding item 0"),
    ((Move(0, 2), Move(1, 1), Move(0, 3)), "fill placeholder 0 is left empty"),
    ((Move(5, 2),), "item 5 does not exist"),
    ((Move(0, 7),), "placeholder 7 does not exist"),
    ((), "item 0 of type 'wk' is left on placeholder 1 of type 'wq'"),
])
def test_checker_refuses_each_broken_rule_by_name(tour: tuple, words: str):
    """Every rule of a rearrangement has its own error: a checker that skipped one would pass this tour."""
    p = _swap(buffers=2)
    v = check(p, tour)
    assert not v.feasible and any(words in e for e in v.errors), v.errors


def test_checker_refuses_a_free_item_left_where_it_lay():
    """An item without 'at' must be moved onto a placeholder."""
    p = Problem((Item((0.5, 0.5), "a"),), (Placeholder((0.3, 0.0), "*"),), START, START)
    v = check(p, ())
    assert not v.feasible and any("item 0 is left free" in e for e in v.errors)


def test_checker_accepts_every_reference_tour(data_dir: Path):
    """The 42 references' tours pass the checker at their recorded cost."""
    for f in _tiny_files(data_dir):
        p = load(f)
        ref = p.extras["reference"]
        if ref["status"] == "optimal":
            v = check(p, tuple(Move(i, q) for i, q in ref["tour"]))
            assert v.feasible and v.cost == pytest.approx(ref["optimal_cost"], abs=1e-8), f.name


# --- the solvers -------------------------------------------------------------------------------------------

def _reproduces(p: Problem, method: str) -> None:
    ref = p.extras["reference"]
    sol = solve(p, SolveParams(method=method))
    if ref["status"] == "infeasible":
        assert sol.status == "infeasible", (p.name, sol)
    else:
        assert sol.status == "optimal" and sol.cost == pytest.approx(ref["optimal_cost"], abs=1e-8), (p.name, sol)
        assert check(p, sol.tour).feasible


def test_references_bruteforce(data_dir: Path):
    """Brute force reproduces all 42 tiny references (4 infeasible)."""
    for f in _tiny_files(data_dir):
        _reproduces(load(f), "bruteforce")


@pytest.mark.parametrize("stride", [3, pytest.param(1, marks=pytest.mark.slow)])
def test_references_mip(data_dir: Path, stride: int):
    """The mip reproduces the tiny references (every third by default, all 42 in the slow run)."""
    files = _tiny_files(data_dir)
    assert len(files) == 42
    for f in files[::stride]:
        _reproduces(load(f), "mip")


@pytest.mark.parametrize("count", [24, pytest.param(300, marks=pytest.mark.slow)])
def test_mip_equals_bruteforce_on_random_tiny(count: int):
    """On random boards, trays and swaps the mip finds the brute-force optimum, or both say infeasible."""
    for p in random_problems(20261215, count):
        b = solve(p, SolveParams(method="bruteforce"))
        m = solve(p, SolveParams(method="mip"))
        assert m.status == b.status, (p.name, b, m)
        if b.status == "optimal":
            assert m.cost == pytest.approx(b.cost, abs=1e-7), p.name
            assert check(p, m.tour).feasible


def test_greedy_and_heuristic_tours_pass_the_checker():
    """Whatever greedy and heuristic return passes the checker and is never below the optimum."""
    for p in random_problems(7, 30):
        best = solve(p, SolveParams(method="bruteforce"))
        for method in ("greedy", "heuristic"):
            sol = solve(p, SolveParams(method=method))
            if sol.tour:
                assert check(p, sol.tour).feasible and sol.status in ("feasible", "optimal")
                assert sol.cost >= best.cost - 1e-9
                assert sol.bound <= sol.cost + 1e-9


def _nearest_takes_the_only_spot() -> Problem:
    """A red item beside a "*" spot, a green one farther off, and a red spot beyond: the nearest-first
    assignment gives the red item the only spot the green one may end on."""
    items = (Item((0.30, 0.0), "red"), Item((0.60, 0.0), "green"))
    phs = (Placeholder((0.31, 0.0), "*"), Placeholder((0.90, 0.0), "red"))
    return Problem(items, phs, START, START, "nearest_takes_the_only_spot", pick_cost=0.1)


def test_where_the_nearest_pairs_run_out_the_greedy_takes_the_least_distance_assignment():
    """The nearest-first pairs leave the green item no spot (the greedy answered `error` here); the assignment
    of least total distance sends the red item on to its own spot and the green one to the "*" spot."""
    p = _nearest_takes_the_only_spot()
    g = solve(p, SolveParams(method="greedy"))
    assert g.status == "feasible" and check(p, g.tour).feasible
    assert {mv.item: mv.placeholder for mv in g.tour} == {0: 1, 1: 0}
    assert g.cost == pytest.approx(solve(p, SolveParams(method="bruteforce")).cost)


def _swap_behind_a_standing_item(held: bool = False) -> Problem:
    """Red and green items on each other's squares; the one spot either may pass through ("*") holds a yellow
    item that may stay, and only a yellow spot is free: a plan moves the yellow item aside first. `held`: the
    "*" spot is a `fill` spot, so the yellow item (or another) must end there again."""
    items = (Item((0.4, 0.0), "red", at=1), Item((0.3, 0.0), "green", at=0), Item((0.5, 0.0), "yellow", at=2))
    phs = (Placeholder((0.3, 0.0), "red", fill=True), Placeholder((0.4, 0.0), "green", fill=True),
           Placeholder((0.5, 0.0), "*", fill=held), Placeholder((0.6, 0.0), "yellow"))
    return Problem(items, phs, START, START, "swap_behind_a_standing_item", pick_cost=0.1)


def test_the_greedy_moves_a_standing_item_aside_when_a_cycle_has_no_buffer():
    """The only spot the swap may pass through holds an item that may stay there (the greedy answered `error`
    here): the baseline moves it to its own free spot first, then takes the swap through the spot it left."""
    p = _swap_behind_a_standing_item()
    g = solve(p, SolveParams(method="greedy"))
    assert g.status == "feasible" and check(p, g.tour).feasible
    assert g.tour[0] == Move(2, 3) and g.tour[1].placeholder == 2
    assert g.cost >= solve(p, SolveParams(method="bruteforce")).cost - 1e-9


def _pawn_in_storage_beside_the_square() -> Problem:
    """A pawn in storage beside the one empty pawn square, another on a square that must end empty (it must
    move): the nearest pair fills the square from storage, and the pawn that must move goes into storage."""
    items = (Item((0.50, 0.10), "wp", at=1), Item((0.30, 0.0), "wp", at=2))
    phs = (Placeholder((0.50, 0.0), "wp", fill=True), Placeholder((0.50, 0.10), "*"),
           Placeholder((0.30, 0.0), "*", keep_empty=True), Placeholder((0.60, 0.10), "*"))
    return Problem(items, phs, START, START, "pawn_in_storage_beside_the_square", pick_cost=2.0)


def test_the_start_plan_leaves_an_item_that_may_stay_where_a_moving_one_can_fill_the_spot():
    """The baseline's nearest pairs give the square to the pawn in storage and send the other into storage (two
    moves); the least-moves start gives it to the pawn that must move anyway (one move, 2.0 m of pick cost
    less), which the local search alone cannot reach (it keeps the items that move). The heuristic and the mip
    plan that one move and say where the search began; the greedy baseline stays as it is."""
    from arrange.solver.rearrange import start_plan
    from arrange.solver.rearrange.greedy import greedy_plan, least_moves_plan
    from arrange.solver.rearrange.layout import Layout

    p = _pawn_in_storage_beside_the_square()
    lay = Layout(p)
    assert [(m.item, m.placeholder) for m in greedy_plan(lay) or ()] == [(0, 0), (1, 1)]
    assert least_moves_plan(lay) == start_plan(lay, None) == (Move(1, 0),)
    g = solve(p, SolveParams(method="greedy"))
    assert len(g.tour) == 2
    ref = solve(p, SolveParams(method="bruteforce"))
    for method in ("heuristic", "mip"):
        sol = solve(p, SolveParams(method=method))
        assert sol.status == "optimal" and sol.tour == (Move(1, 0),), method
        assert abs(sol.cost - ref.cost) < 1e-9 and sol.cost < g.cost - 2.0
    assert solve(p, SolveParams(method="heuristic")).message.startswith("local search from the least-moves plan")


def test_a_start_plan_through_a_buffer_is_assigned_again_away_from_it():
    """A random tiny tray (seed 1, number 136): the greedy's and the least-moves plan both pass an item through a
    spot and back, 4 moves, 1.863 m after the local search. Pricing the destination that made the item wait
    higher and assigning again gives the optimum, 3 direct moves, 1.283 m; the heuristic reaches it and says
    where its search began."""
    import arrange.solver.rearrange as rearrange
    from arrange.solver.rearrange.layout import Layout

    p = random_problems(1, 200)[136]
    lay = Layout(p)
    tour, how = rearrange.start_plan_from(lay, None)
    ref = solve(p, SolveParams(method="bruteforce"))
    assert how == "the least-moves plan assigned away from buffers"
    assert len(tour or ()) == 3 and abs(check(p, tour).cost - ref.cost) < 1e-9  # type: ignore[arg-type]
    greedy = solve(p, SolveParams(method="greedy"))
    assert len(greedy.tour) == 4 and greedy.cost > ref.cost + 0.5
    sol = solve(p, SolveParams(method="heuristic"))
    assert abs(sol.cost - ref.cost) < 1e-9
    assert sol.message.startswith("local search from the least-moves plan assigned away from buffers")


def test_the_heuristic_says_where_its_plan_came_from_and_when_its_bound_proves_it():
    """Where the greedy finds no plan (status error, and why: the item blocking the swap's only buffer stands
    on a `fill` spot, which the greedy never leaves empty for good), the heuristic's plan is the mip model's
    first one, and it says so; that plan meets the root LP bound, so the answer is `optimal` over the model's
    plans, as the mip's is (it said `feasible` with gap 0 before)."""
    p = _swap_behind_a_standing_item(held=True)
    g = solve(p, SolveParams(method="greedy"))
    assert g.status == "error" and g.message == "greedy: a cycle of moves found no free spot to pass through"
    sol = solve(p, SolveParams(method="heuristic"))
    ref = solve(p, SolveParams(method="bruteforce"))
    assert ref.status == "optimal" and [mv.item for mv in ref.tour][0] == 2
    assert sol.status == "optimal" and abs(sol.cost - ref.cost) < 1e-9 and sol.gap == 0.0
    assert sol.message.startswith("the mip model's first plan (the greedy found none: a cycle of moves")
    assert "optimal over plans in which" in sol.message


def test_a_cycle_passes_through_the_buffer_of_the_item_that_has_one():
    """A random tiny tray: two items on each other's compartments, and the only free one of the farther item's
    class. The item nearest the arm has no buffer; the other one takes it (the greedy answered `error` here, on
    one of the 2 feasible problems of 1 200 random tiny ones, seeds 0-5, where it found no plan)."""
    p = random_problems(1, 20)[19]
    sol = solve(p, SolveParams(method="greedy"))
    assert sol.status == "feasible" and check(p, sol.tour).feasible
    assert sol.cost >= solve(p, SolveParams(method="bruteforce")).cost - 1e-9
    assert [mv.item for mv in sol.tour] == [2, 0, 2]


@pytest.mark.parametrize("name", ["rearrange_11_13", "rearrange_11_34"])
def test_the_greedy_does_cycles_first_when_its_usual_order_leaves_them_no_buffer(data_dir: Path, name: str):
    """The nearest-first assignment gives a free item the last spot a cycle's items may stand on, and the ready
    moves first fill it (the greedy answered `error` on these two references). Cycles first, through a spot that
    is another move's destination, gives a plan the checker accepts, no cheaper than the optimum."""
    p = load(data_dir / "rearrange" / "tiny" / f"{name}.json")
    sol = solve(p, SolveParams(method="greedy"))
    assert sol.status == "feasible" and check(p, sol.tour).feasible
    assert sol.cost >= json.loads((data_dir / "rearrange" / "tiny" / f"{name}.json").read_text())[
        "reference"]["optimal_cost"] - 1e-9
    assert len({mv.item for mv in sol.tour}) < len(sol.tour)  # one item passes through a buffer


def test_swap_needs_a_buffer_and_none_is_infeasible():
    """A two-piece swap costs three moves with a buffer square; without a free spot there is no plan."""
    sol = solve(_swap(), SolveParams(method="mip"))
    assert sol.status == "optimal" and len(sol.tour) == 3
    assert solve(_swap(buffers=0), SolveParams(method="mip")).status == "infeasible"


@pytest.mark.parametrize("method", ["pulp", "shaking"])
def test_methods_without_the_rules_refuse(method: str):
    """pulp and shaking refuse a rearrangement problem and name the fields it uses."""
    with pytest.raises(SolverError, match="items\\[\\].at"):
        solve(_swap(), SolveParams(method=method))


def test_pick_cost_alone_adds_one_per_move(data_dir: Path):
    """On a classic problem pick_cost changes no rule: the optimum grows by pick_cost per item."""
    p = load(data_dir / "typed" / "tiny" / sorted((data_dir / "typed" / "tiny").glob("*.json"))[0].name)
    base = solve(p, SolveParams(method="mip"))
    q = Problem(p.items, p.placeholders, p.start, p.end, p.name, pick_cost=0.25)
    with_pick = solve(q, SolveParams(method="mip"))
    assert with_pick.status == "optimal" and not q.is_rearrangement
    assert with_pick.cost == pytest.approx(base.cost + 0.25 * p.n_items, abs=1e-9)


def test_chess_reset_heuristic_and_greedy(data_dir: Path):
    """A 32-piece reset after a real game: greedy and heuristic plans pass the checker, heuristic no worse."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem

    fin = final_placement(data_dir / "rearrange" / "games" / "legal_1750.pgn")
    p = rearrangement_problem(fin, START_PLACEMENT, 0.1, "legal_reset").problem
    g = solve(p, SolveParams(method="greedy"))
    h = solve(p, SolveParams(method="heuristic", time_limit=1.5))
    assert g.status == "feasible" and h.status in ("feasible", "optimal")
    assert check(p, h.tour).feasible and h.cost <= g.cost + 1e-9 and h.bound <= h.cost + 1e-9


def test_local_search_gains_are_the_simulated_ones():
    """Every neighbour the local search ranks by its computed change of cost changes the simulated cost by
    exactly that much when it is feasible, on a 32-piece set-up (relocations, reversals, exchanges of end
    spots and moves to free storage spots all occur)."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.solver.rearrange.greedy import greedy_plan
    from arrange.solver.rearrange.improve import Sim, apply, candidates
    from arrange.solver.rearrange.layout import Layout

    fin = final_placement(path("rearrange", "games", "evergreen_1852.pgn"))
    p = rearrangement_problem(START_PLACEMENT, fin, 0.1, "evergreen_setup").problem
    lay = Layout(p)
    sim = Sim(lay)
    plan = [(mv.item, mv.placeholder) for mv in greedy_plan(lay)]
    base = sim.cost(plan)
    gains, rows = candidates(sim, plan, limit=10**6)
    kinds = set()
    checked = 0
    for gain, (kind, a, b, c) in zip(gains.tolist(), rows.tolist(), strict=True):
        value = sim.cost(apply(plan, kind, a, b, c))
        if value is not None:
            assert value - base == pytest.approx(gain, abs=1e-9), (kind, a, b, c)
            kinds.add(kind)
            checked += 1
    assert kinds == {0, 1, 2, 3} and checked > 20


def test_iterated_local_search_is_repeatable_and_beats_its_start():
    """From the greedy plan of a 32-piece reset the search returns the same plan on every run (its kicks
    are seeded, their number fixed), no dearer than the greedy's and accepted by the checker."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.solver.rearrange.greedy import greedy_plan
    from arrange.solver.rearrange.improve import improve
    from arrange.solver.rearrange.layout import Layout

    fin = final_placement(path("rearrange", "games", "legal_1750.pgn"))
    p = rearrangement_problem(START_PLACEMENT, fin, 0.1, "legal_setup").problem
    lay = Layout(p)
    g = greedy_plan(lay)
    runs = [improve(lay, g, kicks=40) for _ in range(2)]
    assert runs[0] == runs[1]
    verdict = check(p, runs[0])
    assert verdict.feasible and verdict.cost < check(p, g).cost - 1e-6


def test_mip_starts_from_the_best_direct_plan():
    """The mip first solves the model without buffers (each piece moves once, straight to its square): on a
    32-piece reset that phase proves its optimum quickly, and the answer within the limit is never worse."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.layout import Layout
    from arrange.solver.rearrange.mip import solve_events

    fin = final_placement(path("rearrange", "games", "legal_1750.pgn"))
    p = rearrangement_problem(fin, START_PLACEMENT, 0.1, "legal_reset").problem
    direct = solve_events(EventModel(Layout(p), 0), SolveParams(method="mip"), None, None)
    assert direct.proven and direct.tour is not None
    sol = solve(p, SolveParams(method="mip", time_limit=8.0))
    assert sol.stats.counts["direct_proven"] == 1.0
    assert check(p, sol.tour).feasible and sol.cost <= direct.cost + 1e-9
    assert sol.bound <= sol.cost + 1e-9


def test_direct_plans_are_cleared_once_their_bound_passes_the_plan_known():
    """King and queen swap squares, the other 30 pieces stay in storage: every plan passes a piece through a
    buffer. The direct model (each piece moves once) has no plan but a fractional LP; its search stops once the
    LP bound passes the start plan's cost instead of branching to the node limit, and the answer is proven."""
    from arrange.scenes.chess_rearrange import rearrangement_problem
    from arrange.solver.rearrange import start_plan
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.layout import Layout
    from arrange.solver.rearrange.mip import solve_events

    p = rearrangement_problem({"a8": "bk", "d1": "wq", "e1": "wk"}, {"a8": "bk", "d1": "wk", "e1": "wq"},
                              2.0, "swap").problem
    lay = Layout(p)
    start = start_plan(lay, None)
    assert start is not None
    best = check(p, start).cost
    direct = solve_events(EventModel(lay, 0), SolveParams(method="mip"), start, None, max_nodes=300, cutoff=best)
    assert direct.cleared and direct.tour is None and direct.bound >= best - 1e-9
    assert direct.stats["mip_solves"] == 0
    sol = solve(p, SolveParams(method="mip", node_limit=300))
    assert sol.status == "optimal" and len(sol.tour) == 3 and sol.stats.counts["direct_cleared"] == 1.0
    assert check(p, sol.tour).feasible and abs(sol.bound - sol.cost) <= 1e-9 * sol.cost


def test_dropping_the_slack_cuts_keeps_the_lp_bound():
    """The cut rows the root LP holds with slack leave HiGHS; solved again, the LP has the same optimum."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.layout import Layout
    from arrange.solver.rearrange.mip import _lp_cuts, _Solver

    fin = final_placement(path("rearrange", "games", "reti_tartakower_1910.pgn"))
    model = EventModel(Layout(rearrangement_problem(START_PLACEMENT, fin, 2.0, "reti_setup").problem), 0)
    s = _Solver(model, SolveParams(method="mip"), mtz=True)
    for _ in range(15):
        s.h.run()
        cuts = _lp_cuts(model, s.values())
        if not cuts:
            break
        s.add_cuts(cuts)
    s.h.run()
    value = s.h.getInfo().objective_function_value
    rows = s.h.getNumRow()
    dropped = s.purge_slack()
    assert dropped > 0 and s.h.getNumRow() == rows - dropped and s.h.getNumRow() >= s.first_cut_row
    s.h.run()
    assert abs(s.h.getInfo().objective_function_value - value) <= 1e-7 * abs(value)


def test_arcs_fixed_for_good_leave_the_highs_model_and_cuts_still_land():
    """Arcs fixed at 0 by reduced costs are deleted from HiGHS with their position rows; a cut added after that
    keeps its coefficients on the arcs left, and the solution maps back with the dropped arcs at 0."""
    import numpy as np

    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.solver.rearrange.events import CutRow, EventModel
    from arrange.solver.rearrange.layout import Layout
    from arrange.solver.rearrange.mip import _Solver

    fin = final_placement(path("rearrange", "games", "legal_1750.pgn"))
    model = EventModel(Layout(rearrangement_problem(fin, START_PLACEMENT, 0.1, "legal_reset").problem), 0)
    s = _Solver(model, SolveParams(method="mip"), mtz=True)
    cols, rows = s.h.getNumCol(), s.h.getNumRow()
    drop = np.arange(0, model.n_arcs, 3)
    s.drop_arcs(drop)
    assert s.h.getNumCol() == cols - len(drop) and s.h.getNumRow() == rows - len(drop)
    side = np.zeros(model.n_nodes, dtype=bool)
    side[model.F] = True
    cut = CutRow(side, (int(model.F[0]),), 0.0)
    s.add_cuts([cut])
    idx, val, _, _ = model.cut_coefficients(cut)
    want = {int(s.pos[c]): v for c, v in zip(idx, val, strict=True) if s.pos[c] >= 0}
    lp = s.h.getLp()
    a = lp.a_matrix_  # column-wise
    got = {}
    for c in range(s.h.getNumCol()):
        for k in range(a.start_[c], a.start_[c + 1]):
            if a.index_[k] == s.h.getNumRow() - 1:
                got[c] = a.value_[k]
    assert got == want and len(got) < len(idx)
    s.h.run()
    x = s.values()
    assert x.shape == (model.n_arcs + model.n_vis,) and np.all(x[drop] == 0.0)


def test_two_path_cuts_hold_for_every_plan_and_lift_the_root_bound():
    """Every plan's column vector meets every two-path cut found on an LP answer (the cuts are valid: checked on
    brute-force optima of random tiny problems, each against cuts from its own root LP); on a 32-piece reset
    whose order cuts leave the root 3 % below the plan, the two-path cuts close the gap (4.895 -> 5.058)."""
    import numpy as np

    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.flowcuts import separate_flows
    from arrange.solver.rearrange.layout import Layout
    from arrange.solver.rearrange.mip import _Solver

    def root(model: EventModel, flows: bool) -> tuple[float, list]:
        s = _Solver(model, SolveParams(method="mip"))
        found: list = []
        for _ in range(200):
            s.h.run()
            x = s.values()
            cuts = model.separate(x) or model.separate_conflicts(x)
            if not cuts and flows:
                cuts = separate_flows(model, x)
                found += cuts
            if not cuts:
                return s.h.getInfo().objective_function_value, found
            s.add_cuts(cuts)
        raise AssertionError("no end of cut rounds")

    checked = 0
    for p in random_problems(7, 150):
        b = solve(p, SolveParams(method="bruteforce"))
        if b.status != "optimal" or not b.tour:
            continue
        model = EventModel(Layout(p), 1)
        x = model.tour_to_x(b.tour)
        if x is None:
            continue
        for cut in root(model, True)[1]:
            idx, val, lo, _ = model.cut_coefficients(cut)
            assert float(np.dot(x[idx], val)) >= lo - 1e-9, p.name
            checked += 1
    assert checked >= 20
    fin = final_placement(path("rearrange", "games", "reti_tartakower_1910.pgn"))
    p = rearrangement_problem(fin, START_PLACEMENT, 0.1, "reti_reset").problem
    model = EventModel(Layout(p), 0)
    plain, _ = root(model, False)
    lifted, cuts = root(model, True)
    assert plain < 4.90 and cuts and lifted == pytest.approx(5.0580, abs=1e-3)
    plan = solve(p, SolveParams(method="heuristic"))  # a direct plan at the lifted bound: it is optimal among them
    assert plan.cost == pytest.approx(lifted, abs=1e-6) and plan.stats.counts.get("buffer_moves", 0) == 0


def test_plans_through_a_buffer_are_bounded_apart():
    """On a 32-piece set-up a pass through a buffer costs a move more: the LP bound of the plans with a pass
    clears the start plan, so the search spends its time on the direct plans and the answer's bound is theirs."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem

    fin = final_placement(path("rearrange", "games", "legal_1750.pgn"))
    p = rearrangement_problem(START_PLACEMENT, fin, 0.1, "legal_setup").problem
    sol = solve(p, SolveParams(method="mip", time_limit=4.0))
    counts = sol.stats.counts
    assert counts["passing_cleared"] == 1.0 and counts["pass_bound"] >= sol.cost - 1e-6
    assert check(p, sol.tour).feasible and sol.bound <= sol.cost + 1e-9 and sol.gap < 0.03


def test_time_limit_gives_feasible_with_bound():
    """Stopped before a proof, the mip answers feasible with a bound below the cost and a positive gap."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem

    fin = final_placement(path("rearrange", "games", "evergreen_1852.pgn"))
    p = rearrangement_problem(fin, START_PLACEMENT, 0.1, "evergreen_reset").problem
    sol = solve(p, SolveParams(method="mip", time_limit=1.5))
    assert sol.status == "feasible" and check(p, sol.tour).feasible
    assert sol.bound < sol.cost and 0 < sol.gap < 1


def test_node_limit_ends_the_search_by_work_not_by_the_clock():
    """With a node limit the search stops after that many branch-and-bound nodes, with no time limit at all:
    the answer says so and two runs give the same plan; a limit below 1 is refused by name."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.solver.rearrange.events import EventModel
    from arrange.solver.rearrange.layout import Layout
    from arrange.solver.rearrange.mip import solve_events

    fin = final_placement(path("rearrange", "games", "legal_1750.pgn"))
    p = rearrangement_problem(START_PLACEMENT, fin, 0.1, "legal_setup").problem
    runs = [solve_events(EventModel(Layout(p), 0), SolveParams(method="mip"), None, None, max_nodes=1)
            for _ in range(2)]
    for r in runs:
        assert not r.proven and r.message == "node limit reached" and r.stats["mip_nodes"] <= 1
        assert r.tour is not None and check(p, r.tour).feasible and r.bound < r.cost
    assert runs[0].tour == runs[1].tour
    with pytest.raises(ValueError, match="node_limit: expected a positive integer, got 0"):
        SolveParams(method="mip", node_limit=0)


def test_node_limit_caps_the_classic_branch_and_cut_too(data_dir: Path):
    """On a problem without rearrangement fields the node limit caps the mip's own branch and cut: one node
    answers feasible with a bound and says why, the same plan twice; methods without a search refuse it."""
    p = load(data_dir / "typed" / "packing" / "packing_11.json")
    runs = [solve(p, SolveParams(method="mip", node_limit=1)) for _ in range(2)]
    full = solve(p, SolveParams(method="mip"))
    for r in runs:
        assert r.status == "feasible" and r.message == "node limit 1 reached"
        assert r.bound <= full.cost + 1e-9 <= r.cost + 2e-9 and r.bound < r.cost
    assert runs[0].tour == runs[1].tour and full.status == "optimal"
    with pytest.raises(ValueError, match="node_limit: only method 'mip' has a branch-and-bound search"):
        SolveParams(method="heuristic", node_limit=5)


def test_time_limit_holds_on_a_large_full_model(data_dir: Path):
    """The demo's 32-piece set-up as it perceived it: HiGHS's analytic centre at the full model's root ignored
    the time limit (72-84 s on a 20 s limit); with it off the solve ends within a few seconds of its limit. (Its
    proof takes about 6 s on 2 shared cores; a faster machine may prove it within the limit.)"""
    p = load(data_dir / "rearrange" / "perceived" / "lasker_thomas_1912_setup_seed1.json")
    t = time.perf_counter()
    sol = solve(p, SolveParams(method="mip", time_limit=3.0))
    took = time.perf_counter() - t
    assert sol.status in ("feasible", "optimal") and check(p, sol.tour).feasible
    if sol.status == "feasible":
        assert "time limit" in sol.message and sol.bound < sol.cost
    assert took < 3.0 + 10.0, f"a 3 s solve took {took:.1f} s"


def test_stopped_before_any_lp_still_has_a_finite_bound():
    """With no time for the model's first LP, the answer is still feasible with a finite bound below the cost."""
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem

    fin = final_placement(path("rearrange", "games", "evergreen_1852.pgn"))
    p = rearrangement_problem(fin, START_PLACEMENT, 0.1, "evergreen_reset").problem
    sol = solve(p, SolveParams(method="mip", time_limit=0.01))
    assert sol.status == "feasible" and check(p, sol.tour).feasible
    assert math.isfinite(sol.bound) and 0 < sol.bound < sol.cost and 0 < sol.gap < 1


def test_simple_bound_never_exceeds_an_optimum(data_dir: Path):
    """The bound known before search is at most every reference optimum of the tiny set."""
    from arrange.solver.rearrange.layout import Layout

    for f in sorted((data_dir / "rearrange" / "tiny").glob("*.json")):
        p = load(f)
        sol = solve(p, SolveParams(method="bruteforce"))
        if sol.tour is not None:
            assert Layout(p).simple_bound() <= sol.cost + 1e-9, f.name


# --- the command line --------------------------------------------------------------------------------------

def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "arrange.cli", *args], capture_output=True, text=True, timeout=120)


def test_cli_solves_a_rearrangement_file_as_json(data_dir: Path):
    """`arrange solve FILE --json` on a reference with a buffer move prints the optimum and exits 0."""
    f = data_dir / "rearrange" / "tiny" / "rearrange_11_08.json"
    out = _cli("solve", str(f), "--json")
    assert out.returncode == 0, out.stderr
    ans = json.loads(out.stdout)
    assert ans["status"] == "optimal" and ans["cost"] == pytest.approx(1.932049316, abs=1e-8)
    assert len(ans["tour"]) == 5 and len({i for i, _ in ans["tour"]}) == 4


def test_cli_infeasible_and_bad_files(tmp_path: Path, data_dir: Path):
    """An infeasible rearrangement exits 1 with status infeasible; a bad 'at' exits 2 naming file and field."""
    out = _cli("solve", str(data_dir / "rearrange" / "tiny" / "rearrange_11_05.json"), "--json")
    assert out.returncode == 1 and json.loads(out.stdout)["status"] == "infeasible"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_doc(items=[{"pos": [0.3, 0.0], "type": "wq", "at": 12}])))
    out = _cli("solve", str(bad))
    assert out.returncode == 2 and "bad.json: items[0].at: placeholder 12 is out of range" in out.stderr
    out = _cli("solve", str(data_dir / "rearrange" / "tiny" / "rearrange_11_08.json"), "--node-limit", "0")
    assert out.returncode == 2 and "--node-limit: expected a positive integer, got '0'" in out.stderr
    out = _cli("solve", str(data_dir / "rearrange" / "tiny" / "rearrange_11_08.json"), "--method", "greedy",
               "--node-limit", "3")
    assert out.returncode == 2 and "node_limit: only method 'mip'" in out.stderr and not out.stdout


def test_contract_merges_moves_in_a_row_of_one_item():
    """Two moves of one item in a row become one; both go when it comes back to its start spot; a move of
    another item in between keeps them."""
    from arrange.solver.rearrange.improve import contract

    at = [15, -1, 2]
    assert contract([(0, 7), (0, 2), (1, 3)], at) == [(0, 2), (1, 3)]
    assert contract([(2, 4), (2, 5), (2, 2)], at) == []
    assert contract([(2, 4), (1, 2), (2, 2)], at) == [(2, 4), (1, 2), (2, 2)]
    assert contract([(1, 4), (1, 5), (1, 6)], at) == [(1, 6)]


def test_a_staging_cell_used_by_two_cycles_keeps_the_start_plan_in_the_model():
    """Twelve items, two swaps (types a-b and c-d) and one staging cell as the only free spot: every plan passes
    two items through it, more than the one pass per placeholder of the default model at this size. The model
    gets the copies the start plan needs, so the mip answers with a plan (it answered no plan at all before)."""
    spot_type = ["b", "a", "d", "c"] + ["a", "b", "c", "d"] * 2
    phs = [Placeholder((0.3 + 0.05 * (k % 4), -0.1 + 0.05 * (k // 4)), t, fill=True) for k, t in enumerate(spot_type)]
    phs.append(Placeholder((0.3, 0.1), "*", keep_empty=True))
    item_type = ["a", "b", "c", "d"] * 3
    items = [Item(phs[k].pos, t, at=k) for k, t in enumerate(item_type)]
    p = Problem.create(items, phs, (0.25, 0.0), pick_cost=1.5)
    sol = solve(p, SolveParams(time_limit=5.0))
    assert sol.status in ("optimal", "feasible") and check(p, sol.tour).feasible
    assert len(sol.tour) == 6 and sum(mv.placeholder == 12 for mv in sol.tour) == 2
    assert sol.stats.counts["buffer_uses_max"] == 2.0
