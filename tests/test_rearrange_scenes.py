"""Scenes that start from objects already standing somewhere: a chess position with the rest of the set in
storage, a tray left badly sorted; and the `--from` input (FEN, PGN) with its errors."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from arrange.perceived import Piece, Pieces
from arrange.pipeline import Seeds
from arrange.scenes import chess, packing, task_of
from arrange.scenes.board import BOARD
from arrange.scenes.common import SceneError
from arrange.scenes.problems import NothingToMove, rearrangement_from_pieces
from arrange.scenes.task import Stage
from arrange.solver import SolveParams, solve

SWAP = "4k3/8/8/8/8/8/8/3KQ3"  # white king on d1, queen on e1: the target swaps them
OPERA = """[Event "Paris"]
[White "Paul Morphy"]
[Black "Duke Karl / Count Isouard"]
[Date "1858.??.??"]
[Result "1-0"]

1. e4 e5 2. Nf3 d6 3. d4 Bg4 4. dxe5 Bxf3 5. Qxf3 dxe5 6. Bc4 Nf6 7. Qb3 Qe7 8. Nc3 c6 9. Bg5 b5
10. Nxb5 cxb5 11. Bxb5+ Nbd7 12. O-O-O Rd8 13. Rxd7 Rxd7 14. Rd1 Qe6 15. Bxd7+ Nxd7 16. Qb8+ Nxb8 17. Rd8# 1-0
"""


def _spec(from_fen: str, target: str = chess.START_FEN, seed: int = 0):  # type: ignore[no-untyped-def]
    return chess.sample(np.random.default_rng(seed), chess.Config(target_fen=target, from_fen=from_fen))


def _pieces_of(spec) -> Pieces:  # type: ignore[no-untyped-def]
    """The spec's objects as perception would report them (test set-up; no simulator)."""
    return Pieces(tuple(Piece(o.type, (o.pos[0], o.pos[1]), o.pos[2], 0.05, 1.0, (float(k), 0.0))
                        for k, o in enumerate(spec.objects)))


def test_start_position_stands_on_its_squares_and_the_rest_in_storage() -> None:
    """The start placement's pieces stand on their squares; the other pieces of the 32-piece set stand in storage
    spots of their colour; every square and storage spot is a slot."""
    spec = _spec(SWAP)
    assert len(spec.objects) == 32
    assert len(spec.slots) == 64 + 32
    on_board = {BOARD.square_of(o.pos[:2]): o.type for o in spec.objects if o.pos[2] == pytest.approx(BOARD.top)}
    assert on_board == {"e8": "bk", "d1": "wk", "e1": "wq"}
    stored = [o for o in spec.objects if o.pos[2] == 0.0]
    assert len(stored) == 29
    assert all((o.pos[1] < 0) == (o.type[0] == "w") for o in stored)  # White's storage at -y
    assert Counter(o.type for o in spec.objects) == Counter({f"{c}{p}": n for c in "wb"
                                                             for p, n in chess.SET_COUNTS.items()})
    squares = {s.name: s for s in spec.slots[:64]}
    assert squares["d1"].type == "wq" and squares["d1"].fill and squares["e4"].keep_empty and squares["e4"].type == "*"
    assert spec == _spec(SWAP)  # one seed, one scene


def test_rearrangement_problem_from_perceived_pieces() -> None:
    """Every piece is an item standing at its square or storage spot; target squares must be filled, the other
    squares end empty, storage takes any piece."""
    spec = _spec(SWAP, "4k3/8/8/8/8/8/8/3QK3")
    pp = rearrangement_from_pieces(spec, _pieces_of(spec), pick_cost=0.1)
    prob = pp.problem
    assert prob.is_rearrangement and prob.pick_cost == 0.1
    assert all(it.at is not None for it in prob.items)
    names = [spec.slots[k].name for k in pp.slot_indices]
    king = next(it for it in prob.items if it.type == "wk")
    assert names[king.at] == "d1"
    assert sum(ph.fill for ph in prob.placeholders) == 3
    assert sum(ph.keep_empty for ph in prob.placeholders) == 61


def test_a_finished_rearrangement_has_nothing_to_move() -> None:
    """A scene already in its target position gives no problem to solve (NothingToMove)."""
    from arrange.perceived import NothingToMove

    spec = _spec(chess.START_FEN)
    with pytest.raises(NothingToMove):
        task_of(spec).plan_problem(_pieces_of(spec), spec, Stage(0))


def test_rearrangement_reading_accounts_for_every_piece() -> None:
    """The task reads the board against the target and names pieces that are neither on a square nor in
    storage, and pieces missing from the set."""
    spec = _spec(SWAP, "4k3/8/8/8/8/8/8/3QK3")
    task = task_of(spec)
    pieces = _pieces_of(spec)
    r = task.read(pieces)
    assert not r.correct and "d1: want wq, found wk" in r.problems
    stray = Pieces((*pieces.pieces[:-1], Piece("bp", (0.2, 0.6), 0.0, 0.05, 1.0, (99.0, 0.0))))
    probs = task.read(stray).problems
    assert any("neither on a square nor in storage" in p for p in probs)
    short = Pieces(pieces.pieces[:-1])
    assert any(p.startswith("missing: 1 black pawn") for p in task.read(short).problems)


def test_pgn_final_position_and_errors_name_the_move() -> None:
    """A PGN's first game is replayed to its final position; an unparsable or illegal move is named by number."""
    assert chess.position_of_pgn(OPERA) == "1n1Rkb1r/p4ppp/4q3/4p1B1/4P3/8/PPP2PPP/2K5"
    with pytest.raises(ValueError, match=r"move 2\. Ke3 is not legal"):
        chess.position_of_pgn("1. e4 e5 2. Ke3 Nc6 *")
    with pytest.raises(ValueError, match=r"move 2\.\.\. Qxh9 does not parse"):
        chess.position_of_pgn("1. e4 e5 2. Nf3 Qxh9 *")
    with pytest.raises(ValueError, match="no moves"):
        chess.position_of_pgn("[Event \"x\"]\n")
    # a game of no moves, closed by its result, ends where it starts: the start position or its FEN header's
    assert chess.position_of_pgn("[Event \"x\"]\n\n*\n") == chess.START_FEN
    study = "4k3/8/8/8/8/8/4P3/4K3"
    assert chess.position_of_pgn(f'[SetUp "1"]\n[FEN "{study} w - - 0 1"]\n\n1-0\n') == study


def test_resorted_tray_has_misplaced_objects_and_a_staging_cell() -> None:
    """`resort` K: K objects stand in compartments of other classes, the tray gains a staging cell that must end
    empty, and the task plans a rearrangement."""
    spec = packing.sample(np.random.default_rng(4), packing.Config(resort=3))
    staging = [s for s in spec.slots if s.keep_empty]
    assert len(staging) == 1 and staging[0].type == "*" and staging[0].name == "staging_0"
    wrong = [o for o in spec.objects if o.pos[2] > 0]
    assert len(wrong) == 3
    by_pos = {(round(s.pos[0], 6), round(s.pos[1], 6)): s for s in spec.slots}
    assert all(by_pos[(round(o.pos[0], 6), round(o.pos[1], 6))].type != o.type for o in wrong)
    pp = task_of(spec).plan_problem(_pieces_of(spec), spec, Stage(0))
    assert pp.problem.is_rearrangement and sum(it.at is not None for it in pp.problem.items) == 3
    plain = packing.sample(np.random.default_rng(4), packing.Config())
    assert not any(s.keep_empty for s in plain.slots)


def test_a_lost_piece_leaves_empty_the_spot_no_piece_holds() -> None:
    """Target rooks on a1 and b1, the one rook left stands on b1 (the other lost): a1 is the spot that cannot
    be filled, and the rook stays. Before, the spots dropped were the last in slot order: b1, so the plan
    carried the rook from b1 to a1."""
    for king, moves in (("4k3", 0), ("3k4", 1)):  # the black king on its target square, or one square off
        spec = _spec(f"{king}/8/8/8/8/8/8/1R2K3", "4k3/8/8/8/8/8/8/RR2K3")
        seen = _pieces_of(spec).pieces
        stored_rook = next(p for p in seen if p.type == "wr" and p.z == 0.0)
        left = Pieces(tuple(p for p in seen if p is not stored_rook))
        if not moves:
            with pytest.raises(NothingToMove, match="a1 cannot be filled: no wr left to put there"):
                rearrangement_from_pieces(spec, left, pick_cost=0.1)
            continue
        pp = rearrangement_from_pieces(spec, left, pick_cost=0.1)
        assert pp.notes == ("a1 cannot be filled: no wr left to put there",)
        names = [spec.slots[k].name for k in pp.slot_indices]
        assert pp.problem.placeholders[names.index("b1")].fill and not pp.problem.placeholders[names.index("a1")].fill
        answer = solve(pp.problem, SolveParams(method="mip"))
        assert [pp.problem.items[m.item].type for m in answer.tour] == ["bk"]


def test_resort_draws_whenever_the_classes_allow_it_and_else_says_how_many_can() -> None:
    """Two classes: K misplaced objects need K compartments of the other class. Every K that some choice of
    objects allows is drawn, each object in its own compartment of another class; a K beyond that is refused
    with the most that can, and why. Before, the draw took its K objects at random first:
    `--objects 12 --classes 2 --resort 6 --seed 4` was refused though 7 can stand out of class."""
    for seed in range(10):
        for k in (1, 6, 9, 12):
            cfg = packing.Config(n_objects=12, n_classes=2, resort=k)
            try:
                spec = packing.sample(np.random.default_rng(Seeds.of(seed).scene), cfg)
            except SceneError as e:
                most = int(re.search(r"at most (\d+) of these 12 can \(", str(e)).group(1))  # type: ignore[union-attr]
                assert most < k and "compartments" in str(e)
                continue
            by_pos = {(round(s.pos[0], 6), round(s.pos[1], 6)): s for s in spec.slots}
            wrong = [by_pos[(round(o.pos[0], 6), round(o.pos[1], 6))] for o in spec.objects if o.pos[2] > 0]
            assert len(wrong) == k == len({s.name for s in wrong}) == len(spec.extras["resorted"])  # type: ignore[arg-type]
            stood = [o for o in spec.objects if o.pos[2] > 0]
            assert all(s.type not in (o.type, "*") for s, o in zip(wrong, stood, strict=True))


@pytest.mark.parametrize("args,words", [
    (["--from", "4k2P/8/8/8/8/8/8/4K3"], "--from: '4k2P/8/8/8/8/8/8/4K3' is not a legal placement: pawns on"),
    (["--from", "8/8/8/8/8/8/8/4K3"], "a king is missing"),
    (["--target", "empty"], "--target: 'empty' is not a legal placement: the board is empty"),
    (["--from", "QQ2k3/8/8/8/8/8/8/4K3"], "the set has 1"),
    (["--from", "{bad}"], "move 2... Qxh9 does not parse"),
    (["--from", "{missing}"], "cannot read"),
])
def test_bad_from_exits_2_and_writes_nothing(tmp_path: Path, args: list[str], words: str) -> None:
    """An illegal --from FEN, a PGN with a bad move, a missing file, an empty board as the target of a scatter
    (nothing to set up): exit 2, the message names it, no folder."""
    bad = tmp_path / "bad.pgn"
    bad.write_text("1. e4 e5 2. Nf3 Qxh9 *")
    args = [a.replace("{bad}", str(bad)).replace("{missing}", str(tmp_path / "nope.pgn")) for a in args]
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "arrange.cli", "chess", *args, "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert words in r.stderr
    assert not out.exists()


@pytest.mark.parametrize("args,words", [
    (["chess", "--from", "start", "--target", "empty"], "'shaking' cannot plan this run: it starts from a position"),
    (["pack", "--resort", "2"], "'shaking' cannot plan this run: it re-sorts 2 object(s)"),
    (["conveyor", "--faults", "knock"], "'shaking' cannot plan this run: it meets faults (knock)"),
])
def test_a_method_that_cannot_plan_from_occupied_spots_is_refused_up_front(tmp_path: Path, args: list[str],
                                                                          words: str) -> None:
    """--method shaking on a run that plans from where objects stand (a start position, a re-sort, faults):
    exit 2 before the run, the message names why and the methods that can, no folder."""
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "arrange.cli", *args, "--method", "shaking", "--out", str(out),
                        "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert words in r.stderr and "use mip, greedy or heuristic" in r.stderr, r.stderr
    assert not out.exists()


def test_the_heuristic_plans_a_demo_from_a_position(tmp_path: Path) -> None:
    """--method heuristic is a demo method on the command line too: a one-move set-up ends correct, the summary
    names the method."""
    r = subprocess.run([sys.executable, "-m", "arrange.cli", "chess", "--from", "start", "--target",
                        "rnbqkbnr/pppppppp/8/8/4P3/8/PPPP1PPP/RNBQKBNR b KQkq - 0 1", "--method", "heuristic",
                        "--out", str(tmp_path), "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "(heuristic, optimal)" in r.stdout and "final state      correct" in r.stdout, r.stdout


def test_named_and_empty_placements() -> None:
    """'start' and 'empty' name placements; the empty board is a start (every piece in storage) or, from a start
    position, a target (every piece into storage), never the target of a scatter."""
    assert chess.parse_target("start") == chess.parse_target(chess.START_FEN)
    assert chess.parse_target("Empty", allow_empty=True) == chess.parse_target("8/8/8/8/8/8/8/8 w - - 0 1",
                                                                               allow_empty=True) == {}
    with pytest.raises(ValueError, match="target_fen: 'empty' is not a legal placement: the board is empty"):
        chess.Config(target_fen="empty")
    spec = _spec("empty")
    assert len(spec.objects) == 32 and all(o.pos[2] == 0.0 for o in spec.objects)  # all in storage
    assert task_of(spec).needed_moves() == 32
    spec = _spec("start", target="empty")
    assert all(s.keep_empty for s in spec.slots[:64]) and not any(s.fill for s in spec.slots)
    assert task_of(spec).needed_moves() == 32


SCHOLAR = '[Event "Scholar\'s mate"]\n\n1. e4 e5 2. Bc4 Nc6 3. Qh5 Nf6 4. Qxf7# 1-0\n'


def _demo(tmp_path: Path, *args: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    import json

    from arrange.cli import main

    code = main(["chess", *args, "--out", str(tmp_path), "--quiet", "--time-limit", "20"])
    return code, json.loads((tmp_path / "report.json").read_text())


def _pack_correct(tmp_path: Path, *args: str) -> dict:  # type: ignore[type-arg]
    """The report of `arrange pack ARGS`, which must end with exit 0, correct by perception and ground truth."""
    import json

    from arrange.cli import main

    code = main(["pack", *args, "--out", str(tmp_path), "--quiet"])
    doc = json.loads((tmp_path / "report.json").read_text())
    fs = doc["final_state"]
    assert code == 0 and fs["perceived_correct"] and fs["ground_truth_correct"], fs["problems"]
    return doc  # type: ignore[no-any-return]


def test_swap_needs_a_buffer_and_ends_correct(tmp_path: Path) -> None:
    """King and queen on each other's squares: one of them waits on a free square (or in storage) while the
    other moves; the board ends as the target by perception and by ground truth; every piece accounted for."""
    code, doc = _demo(tmp_path, "--from", SWAP, "--target", "4k3/8/8/8/8/8/8/3QK3", "--seed", "1")
    fs = doc["final_state"]
    assert code == 0 and fs["perceived_correct"] and fs["ground_truth_correct"], fs["problems"]
    assert fs["perceived"] == fs["ground_truth"] == "4k3/8/8/8/8/8/8/3QK3"
    placed = [m for m in doc["moves"] if m["outcome"] == "placed"]
    assert any(m["slot"] not in ("d1", "e1") for m in placed)  # a buffer move
    assert doc["buffer_moves"] == 1 == len(placed) - 2  # counted as such in the report
    assert "placed, 1 through a buffer, 0 repair round(s)" in (tmp_path / "report.md").read_text()
    assert len([o for o in doc["objects"] if o["slot"] is not None]) == 32  # on a square or in storage


def test_reset_after_a_short_game(tmp_path: Path) -> None:
    """After Scholar's mate the arm resets the board to the start position, the captured pawn coming out of
    storage; both readings agree and every piece of the set is on a square or in storage."""
    pgn = tmp_path / "scholar.pgn"
    pgn.write_text(SCHOLAR)
    code, doc = _demo(tmp_path / "run", "--from", str(pgn), "--seed", "2")
    fs = doc["final_state"]
    assert code == 0 and fs["correct"], fs["problems"]
    assert fs["ground_truth"] == chess.START_FEN
    assert len([o for o in doc["objects"] if o["slot"] is not None]) == 32


def test_a_piece_nudged_off_its_square_before_its_move_is_named_as_such(tmp_path: Path) -> None:
    """Scholar's mate, seed 0: the pawn set down on e7 nudges the queen on f7, the square a later move fills once
    the queen has left. The look before the next move finds the queen off the point it is to be picked at, says
    so (not that f7 is taken by something new), and the re-planned round ends correct."""
    pgn = tmp_path / "scholar.pgn"
    pgn.write_text(SCHOLAR)
    code, doc = _demo(tmp_path / "run", "--from", str(pgn), "--seed", "0")
    assert code == 0 and doc["final_state"]["correct"], doc["final_state"]["problems"]
    said = [n["text"] for n in doc["notices"] if "no longer free" in n["text"]]
    assert len(said) == 1 and "slot f7 is no longer free as planned: the object to be taken from it stands" in said[0]
    assert doc["repair_rounds"] == 1


def test_a_cross_a_neighbours_pick_left_leaning_is_moved_as_the_cross_it_was(tmp_path: Path) -> None:
    """Two classes, 6 objects in the other class's compartments: picking a cross between two full compartments
    pushes the cross beside it onto a wall (16 degrees), where perception no longer types it. The run plans it as
    the cross read there before, its grasp stands it up, and the tray ends correct by both readings. Before, the
    plan went around it and it stayed in a cube's compartment."""
    doc = _pack_correct(tmp_path, "--objects", "12", "--classes", "2", "--resort", "6", "--seed", "4")
    recalled = [n["text"] for n in doc["notices"] if "planned as the yellow_cross read there before" in n["text"]]
    assert len(recalled) == 1 and "no longer typed" in recalled[0]


def test_a_cube_pushed_over_in_the_compartment_it_was_set_down_in_is_put_back(tmp_path: Path) -> None:
    """Two classes, 7 objects out of class: the pick of the cross beside a cube just set down in red_cube_7 tips
    it onto a wall (its top view 9 mm off, untyped). The run remembers what it set down where, plans the blob as
    that cube, and picks it up and puts it back. Before, the plan left red_cube_7 out and the run ended not
    correct by both readings."""
    doc = _pack_correct(tmp_path, "--objects", "12", "--classes", "2", "--resort", "7", "--seed", "4")
    texts = [n["text"] for n in doc["notices"]]
    recalled = [t for t in texts if "planned as the red_cube the arm set down in red_cube_7" in t]
    assert recalled and "no longer typed" in recalled[0]
    assert any("no longer typed in its compartment red_cube_7: picked up and put back" in t for t in texts)


def test_the_arm_in_view_beside_a_slot_is_not_an_object_in_it(tmp_path: Path) -> None:
    """Two classes, 3 objects out of class: with the arm stepped aside over the tray, its hand read as a 14 cm
    blob beside the next slots, between the depth samples that tell whether the arm hides a spot. Before, each
    such look ended the round ("slot yellow_cross_0 is no longer free") and the run ran out of rounds with 7 of
    12 moves left; now the arm counts as hiding the spot, the loop looks again from the park pose, and the tray
    ends correct in one round."""
    doc = _pack_correct(tmp_path, "--objects", "12", "--classes", "2", "--resort", "3", "--seed", "4")
    assert not any("no longer free" in n["text"] for n in doc["notices"])
    assert doc["repair_rounds"] == 0


def test_a_board_already_in_its_target_has_nothing_to_move(tmp_path: Path) -> None:
    """--from the target itself: no move, exit 0, correct by both readings, and the summary and report.md say
    there was nothing to move rather than that the run stopped early; the 32 pieces that reading found are
    counted."""
    r = subprocess.run([sys.executable, "-m", "arrange.cli", "chess", "--from", "start", "--out", str(tmp_path),
                        "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "nothing to move  the first reading found every object where the target wants it" in r.stdout
    assert "pieces found     32 (the target needs 0 moves or more)" in r.stdout
    assert "stopped early" not in r.stdout
    md = (tmp_path / "report.md").read_text()
    assert "Nothing to move:" in md and "Stopped early" not in md
    assert "- objects found by perception: 32" in md
    assert json.loads((tmp_path / "report.json").read_text())["pieces_found"] == 32


@pytest.mark.slow
def test_clear_the_board_into_storage(tmp_path: Path) -> None:
    """From the start position to the empty board: all 32 pieces end in storage, by perception and by ground
    truth."""
    code, doc = _demo(tmp_path, "--from", "start", "--target", "empty", "--seed", "3")
    fs = doc["final_state"]
    assert code == 0 and fs["correct"], fs["problems"]
    assert fs["perceived"] == fs["ground_truth"] == "8/8/8/8/8/8/8/8"
    assert sum(m["outcome"] == "placed" for m in doc["moves"]) == 32
    assert len([o for o in doc["objects"] if o["slot"] is not None]) == 32


def test_the_demos_end_a_search_by_work_so_the_seed_decides_the_plan() -> None:
    """A demo's mip stops at its node limit, not at the clock: on a 32-piece reset that is not proven within the
    limit, two solves give the same plan, say why they stopped, and stay far inside the time cap."""
    from arrange.datasets import path
    from arrange.runs import DemoConfig
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.scenes.rig import BOARD_PICK_COST
    from arrange.solver import check, solve

    fin = final_placement(path("rearrange", "games", "evergreen_1852.pgn"))
    cfg = DemoConfig(node_limit=20)
    params = cfg.solve_params(seed=7)
    assert params.node_limit == 20 and params.time_limit == cfg.time_limit == 60.0
    assert DemoConfig(method="greedy").solve_params(seed=7).node_limit is None  # no search to limit
    p = rearrangement_problem(fin, START_PLACEMENT, BOARD_PICK_COST, "evergreen_reset").problem
    runs = [solve(p, params) for _ in range(2)]
    for r in runs:
        assert r.status == "feasible" and r.message == "node limit reached" and r.seconds < 30
        assert check(p, r.tour).feasible and r.bound < r.cost
    assert runs[0].tour == runs[1].tour
    with pytest.raises(ValueError, match="node_limit: expected a positive integer or None, got 0"):
        DemoConfig(node_limit=0)


def test_a_plan_not_proven_says_why_in_the_summary_and_the_report(tmp_path: Path) -> None:
    """A round stopped by the node limit: the summary's 'not proven' line and report.md's tour line give the
    message and the gap; a proven round gives neither."""
    from dataclasses import replace

    from arrange.cli import summary
    from arrange.datasets import path
    from arrange.pipeline import prepare
    from arrange.record import report_doc, report_md, stop_reason
    from arrange.runs import DemoConfig, DemoResult, RoundRecord
    from arrange.scenes.chess_rearrange import START_PLACEMENT, final_placement, rearrangement_problem
    from arrange.scenes.rig import BOARD_PICK_COST
    from arrange.solver import SolveParams, solve

    fin = final_placement(path("rearrange", "games", "evergreen_1852.pgn"))
    p = rearrangement_problem(fin, START_PLACEMENT, BOARD_PICK_COST, "evergreen_reset").problem
    stopped = solve(p, SolveParams(method="mip", node_limit=1))
    assert stopped.status == "feasible" and stopped.message == "node limit reached"
    cfg = DemoConfig(seed=3)
    rec = RoundRecord(0, 0, p, tuple(range(p.n_placeholders)), stopped, stopped.cost, p.n_items)
    res = DemoResult(cfg, prepare(cfg), (rec,), (), None, (), {}, {"solve": stopped.seconds}, p.n_items)
    why = stop_reason(res)
    assert why == f"node limit reached, gap {100 * stopped.gap:.2f} %" and 0 < stopped.gap < 0.05
    assert f"not proven       {why}" in summary(res, tmp_path, 1.0)
    assert f"(mip, feasible: {why})" in report_md(res, report_doc(res), [])
    proven = replace(rec, solution=replace(stopped, status="optimal", bound=stopped.cost))
    assert stop_reason(replace(res, rounds=(proven,))) == ""
    assert "not proven" not in summary(replace(res, rounds=(proven,)), tmp_path, 1.0)


def test_in_a_crowded_tray_the_object_in_the_way_of_a_stand_up_moves_where_it_is_not(tmp_path: Path) -> None:
    """Two classes, 7 objects out of class: a cross picked against its neighbours stays on the opened fingers
    and falls on its side in the tray. The neighbour in the way of its stand-up had nowhere to go (every free
    slot lies within 16 cm of the lying cross), so the run ended with it lying. Now the neighbour goes to the
    nearest free slot where it is not in the fingers' or the hand's way, the cross is stood up and packed, and
    both readings end correct."""
    doc = _pack_correct(tmp_path, "--objects", "12", "--classes", "2", "--resort", "7", "--seed", "7")
    cleared = [n["text"] for n in doc["notices"] if "stands in the way of gripping the object lying" in n["text"]]
    assert len(cleared) == 1 and cleared[0].endswith("moved to yellow_cross_6")


@pytest.mark.slow
def test_a_cylinder_pushed_over_in_its_own_compartment_is_stood_up_with_the_way_cleared(tmp_path: Path) -> None:
    """Four classes, all 12 out of class: a cross's pick between full compartments pushes the cylinder beside it
    to 72 degrees in its own compartment, propped on a wall. Perception reads it lying, memory types it as the
    cylinder; picked up as if upright it stays as it was, so it is stood up: three neighbours move out of the
    hand's way, each to the nearest compartment of its class out of the way or, where none is, into the staging
    cell, which a repair round empties (the third went there on the machine this test was written on, and goes
    to a prism compartment on another with the same package versions), and the tray ends correct by
    both readings. Before, it stayed pushed over."""
    doc = _pack_correct(tmp_path, "--objects", "12", "--classes", "4", "--resort", "12", "--seed", "8")
    texts = [n["text"] for n in doc["notices"]]
    assert any("green_cylinder_1: picked up and put back" in t for t in texts)
    cleared = [t for t in texts if "stands in the way of gripping the object lying" in t]
    assert len(cleared) == 3
    assert all(re.search(r"the (\w+) at .*: moved to (\1_\d+|staging_0)$", t) for t in cleared)

@pytest.mark.parametrize("lean", [12.0, 14.0])
def test_a_cross_left_leaning_in_its_own_compartment_is_picked_up_and_put_back(lean: float) -> None:
    """A cross stands in its own compartment leaning on the wall (12 and 14 degrees, the foot of one arm on the
    wall's top edge, as a pick beside it once left one): perception types it but reads the lean from its top's
    slope, the plan leaves it, the repair round picks it up and puts it back, and both readings end correct.
    Ground truth does not count a lean past 7 degrees placed; before the slope was read, perception did."""
    import math
    from dataclasses import replace

    import pybullet as pb

    from arrange.pipeline import prepare, run_demo
    from arrange.runs import DemoConfig
    from arrange.scenes.spec import SceneObject
    from arrange.sim.scene import BuiltScene, object_poses
    from arrange.sim.world import World

    cfg = DemoConfig(demo="pack", seed=0, n_objects=12, resort=3)
    spec = prepare(cfg)
    k = next(i for i, o in enumerate(spec.objects)
             if o.type == "yellow_cross" and not any(s.covers(o.pos) for s in spec.slots))
    slot = next(s for s in spec.slots if s.type == "yellow_cross" and not any(s.covers(o.pos) for o in spec.objects))
    width, a = spec.kinds["yellow_cross"].width, math.radians(lean)

    def tip(world: World, built: BuiltScene) -> None:
        body, c = built.object_ids[k], world.client
        info = pb.getDynamicsInfo(body, -1, physicsClientId=c)
        base = (slot.pos[0] + slot.size[0] / 2 + 0.002 - 0.5 * width * math.cos(a), slot.pos[1],
                slot.pos[2] + 0.5 * width * math.sin(a) + 0.0005)  # the +x arm's foot on the wall's top
        com, orn = pb.multiplyTransforms(base, pb.getQuaternionFromEuler((0.0, -a, 0.0)), info[3], info[4])
        pb.resetBasePositionAndOrientation(body, com, orn, physicsClientId=c)
        world.step(240)
        assert abs(math.degrees(object_poses(world, built)[k].tilt) - lean) < 1.5  # it stays leaning

    objects = list(spec.objects)
    objects[k] = SceneObject("yellow_cross", slot.pos, 0.0)
    res = run_demo(cfg, spec=replace(spec, objects=tuple(objects)), setup=tip)
    assert res.correct, res.verdict
    reseated = [n["text"] for n in res.extras["notices"] if "picked up and put back" in n["text"]]
    assert len(reseated) == 1 and f"yellow_cross at ({slot.pos[0]:.2f}" in reseated[0]
    assert f"leans in its compartment {slot.name}" in reseated[0]
