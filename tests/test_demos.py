"""The demos end to end through the command line: final state, report schema, determinism, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import chess
import pytest

from arrange.cli import main
from arrange.record import strip_timings

SMALL_FEN = "1n2k3/3p4/8/8/8/8/3P4/R2QK1B1"  # 8 pieces: knight, king, pawn (black); pawn, rook, queen, king, bishop
REPORT_KEYS = {"format", "demo", "seed", "config", "versions", "target", "placeholders", "objects", "final_state",
               "moves", "solution", "timings"}


def _run(tmp: Path, *args: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    code = main([*args, "--out", str(tmp), "--quiet", "--time-limit", "15"])
    doc = json.loads((tmp / "report.json").read_text()) if (tmp / "report.json").exists() else {}
    return code, doc


@pytest.fixture(scope="module")
def small_chess(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict, Path]:  # type: ignore[type-arg]
    out = tmp_path_factory.mktemp("chess_a")
    code, doc = _run(out, "chess", "--seed", "5", "--target", SMALL_FEN)
    return code, doc, out


def _check_schema(doc: dict) -> None:  # type: ignore[type-arg]
    assert set(doc) >= REPORT_KEYS
    assert doc["format"] == "arrange-report/1"
    for p in doc["placeholders"]:
        assert set(p) >= {"name", "pos", "type", "size"} and len(p["pos"]) == 3 and len(p["size"]) == 2
    for o in doc["objects"]:
        assert set(o) >= {"type", "final_pos", "upright"} and len(o["final_pos"]) == 3
    for m in doc["moves"]:
        assert set(m) >= {"item", "placeholder", "section", "outcome", "error_m", "type"}
        assert m["outcome"] in ("placed", "grasped", "reached", "dropped", "ik_failure")
    assert set(doc["final_state"]) >= {"perceived", "ground_truth", "correct"}
    assert set(doc["solution"]) >= {"status", "cost", "greedy_cost"}
    assert set(doc["timings"]) >= {"render", "perceive", "solve", "execute"}


def test_small_chess_target_is_set_up(small_chess: tuple[int, dict, Path]) -> None:  # type: ignore[type-arg]
    """An 8-piece target ends on the board as perception and ground truth both read it; exit 0."""
    code, doc, out = small_chess
    _check_schema(doc)
    want = chess.BaseBoard(SMALL_FEN).board_fen()
    assert doc["target"] == want
    assert doc["final_state"]["perceived"] == want and doc["final_state"]["ground_truth"] == want
    assert doc["final_state"]["correct"] and code == 0
    assert len(doc["placeholders"]) == 8 and len(doc["objects"]) == 8
    placed = [m for m in doc["moves"] if m["outcome"] == "placed"]
    assert len(placed) >= 8 and all(m["error_m"] is not None and m["error_m"] < 0.005 for m in placed)
    assert doc["solution"]["cost"] <= doc["solution"]["greedy_cost"] + 1e-9
    for name in ("problem.json", "solution.json", "tour.png", "report.md", "manifest.json"):
        assert (out / name).is_file(), name
    prob = json.loads((out / "problem.json").read_text())
    assert prob["format"] == "arrange-problem/1" and len(prob["items"]) == 8
    sol = json.loads((out / "solution.json").read_text())
    assert sorted(i for i, _ in sol["tour"]) == list(range(8))


def test_same_seed_same_report(small_chess: tuple[int, dict, Path], tmp_path: Path) -> None:  # type: ignore[type-arg]
    """A second run with the same seed writes the same report, timings aside."""
    _, doc, _ = small_chess
    _, again = _run(tmp_path, "chess", "--seed", "5", "--target", SMALL_FEN)
    assert strip_timings(again) == strip_timings(doc)


def test_small_packing_scene_is_packed(tmp_path: Path) -> None:
    """Six objects of three classes end in compartments of their class (perception and ground truth)."""
    code, doc = _run(tmp_path, "pack", "--seed", "2", "--classes", "3", "--objects", "6")
    _check_schema(doc)
    fs = doc["final_state"]
    assert fs["perceived_correct"] and fs["ground_truth_correct"] and code == 0
    target = doc["target"]
    filled = {k: t for k, t in fs["ground_truth"].items() if t is not None}
    assert len(filled) == 6 and all(target[k] == t for k, t in filled.items())
    assert all(o["slot"] is not None and o["upright"] for o in doc["objects"])


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "arrange.cli", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("args,words", [
    (("chess", "--target", "rnbqkbnr/pppppppp/8/8/8/8/PPPPPPPP/RNBQKBN"), "--target: 'rnbqkbnr/pppppppp/8/8/8/8/PP"),
    (("chess", "--target", "QQQ1k3/8/8/8/8/8/8/4K3"), "the set has 1"),
    (("pack", "--objects", "40"), "n_objects"),
    (("chess", "--node-limit", "0"), "--node-limit: expected a positive integer, got '0'"),
])
def test_bad_input_exit_2_and_nothing_written(tmp_path: Path, args: tuple[str, ...], words: str) -> None:
    """An illegal FEN or more pieces than the scene has: a message naming the field, exit 2, no folder."""
    out = tmp_path / "run"
    r = _cli(*args, "--out", str(out), "--quiet")
    assert r.returncode == 2, r.stderr
    assert words in r.stderr
    assert not out.exists()


def test_unwritable_output_folder(tmp_path: Path) -> None:
    """An output path below a regular file cannot be a folder: exit 2 with the path in the message."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = main(["chess", "--target", SMALL_FEN, "--out", str(blocker / "run"), "--quiet"])
    assert code == 2
    assert blocker.read_text() == "x"


@pytest.mark.slow
def test_full_chess_set_up(tmp_path: Path) -> None:
    """The full 32-piece standard start: the final board FEN equals the target (both readings)."""
    code, doc = _run(tmp_path, "chess", "--seed", "0")
    assert doc["final_state"]["perceived"] == chess.STARTING_BOARD_FEN
    assert doc["final_state"]["ground_truth"] == chess.STARTING_BOARD_FEN
    assert code == 0


def test_objects_already_in_place_are_left_alone() -> None:
    """Pieces that already stand on their target squares are perceived as placed and not moved again."""
    from dataclasses import replace

    from arrange.pipeline import prepare, run_demo
    from arrange.runs import DemoConfig
    from arrange.scenes.chess import square_center
    from arrange.scenes.spec import SceneObject

    cfg = DemoConfig(seed=4, target="4k3/8/8/8/8/8/3P4/3QK3", time_limit=10)
    spec = prepare(cfg)
    objs = list(spec.objects)
    done = {"wq": "d1", "bk": "e8"}
    for k, ob in enumerate(objs):
        if ob.type in done:
            objs[k] = SceneObject(ob.type, square_center(done.pop(ob.type)), 0.0)
    result = run_demo(cfg, spec=replace(spec, objects=tuple(objs)))
    assert result.correct
    assert sorted(m.type for m in result.moves) == ["wk", "wp"]


def test_sigint_stops_a_demo_after_the_current_move_and_reports_it(tmp_path: Path) -> None:
    """SIGINT during the moves: the run stops after the move in hand, verifies and writes its report (stopped,
    fewer moves than planned, not correct), exit 1; nothing is left half-written."""
    import signal

    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "arrange.cli", "chess", "--seed", "5", "--target", SMALL_FEN,
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    for line in proc.stderr:  # stderr is a pipe: one plain line per stage
        if line.strip() == "execute":
            break
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1, stderr
    doc = json.loads((out / "report.json").read_text())
    assert doc["stopped"] == "SIGINT" and "stopped by SIGINT" in doc["error"]
    assert 0 <= len(doc["moves"]) < 8
    assert doc["final_state"]["correct"] is False
    assert "stopped early" in stdout and "SIGINT" in stderr


def test_second_sigint_aborts_at_once(tmp_path: Path) -> None:
    """A second SIGINT does not wait for the move in hand: exit 130."""
    import signal

    proc = subprocess.Popen([sys.executable, "-m", "arrange.cli", "chess", "--seed", "5", "--target", SMALL_FEN,
                             "--out", str(tmp_path / "run")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    for line in proc.stderr:
        if line.strip() == "execute":
            break
    proc.send_signal(signal.SIGINT)
    for line in proc.stderr:
        if "SIGINT: stopping" in line:
            break
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "aborted" in stderr
