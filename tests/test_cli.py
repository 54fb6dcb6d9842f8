"""The command line: `arrange solve` output, JSON answer and exit codes."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from arrange.cli import main
from arrange.datasets import author_csv


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "arrange.cli", *args], capture_output=True, text=True, timeout=300)


def test_solve_json_is_clean_and_optimal(data_dir: Path):
    """--json prints exactly one JSON document (no solver banner) with the optimal cost; exit 0."""
    f = data_dir / "typed" / "tiny" / "tiny_03.json"
    r = run("solve", str(f), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    ref = json.loads(f.read_text())["reference"]["optimal_cost"]
    assert d["status"] == "optimal" and d["method"] == "mip" and abs(d["cost"] - ref) < 1e-6


def test_reader_that_leaves_early_gets_no_traceback(data_dir: Path):
    """stdout closed before the answer is printed (a pipe into `head` that has read enough): no traceback on
    stderr, the exit code of a broken pipe (128 + SIGPIPE)."""
    f = data_dir / "typed" / "tiny" / "tiny_03.json"
    p = subprocess.Popen([sys.executable, "-m", "arrange.cli", "solve", str(f), "--json"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None and p.stderr is not None
    p.stdout.close()
    err = p.stderr.read()
    assert p.wait(timeout=300) == 128 + signal.SIGPIPE
    assert "Traceback" not in err and "Broken pipe" not in err, err


def test_solve_table(data_dir: Path, capsys: pytest.CaptureFixture[str]):
    """The default output is a table with one row per move and a status line."""
    f = data_dir / "typed" / "packing" / "packing_03.json"
    assert main(["solve", str(f), "--method", "greedy"]) == 0
    out = capsys.readouterr().out
    n_items = len(json.loads(f.read_text())["items"])
    assert "status feasible" in out and "method greedy" in out
    assert sum(1 for line in out.splitlines() if line.strip()[:1].isdigit()) == n_items


def test_solve_table_of_a_rearrangement(data_dir: Path, capsys: pytest.CaptureFixture[str]):
    """A rearrangement's table gives where each item stood before its move and marks a move into a spot it
    leaves again (in passing); then the counts."""
    f = data_dir / "rearrange" / "tiny" / "rearrange_11_02.json"  # its optimum passes the queen through a spot
    assert main(["solve", str(f)]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert rows[0] == "rearrange_11_02: 3 items, 5 placeholders, 3 type(s), pick_cost 0.2 per move"
    assert rows[1].split() == ["step", "item", "type", "from", "to"]
    assert rows[2].split() == ["1", "2", "wq", "1", "4", "in", "passing"]
    assert rows[5].split() == ["4", "2", "wq", "4", "2"]
    assert rows[6] == "4 moves (1 in passing), 0 of 3 items not moved"
    f = data_dir / "rearrange" / "tiny" / "rearrange_11_00.json"  # nothing to move
    assert main(["solve", str(f)]) == 0
    assert "0 moves: every item stays where it stands" in capsys.readouterr().out


def test_solve_author_csv(data_dir: Path, capsys: pytest.CaptureFixture[str]):
    """A study CSV with --experiment solves that experiment."""
    f = author_csv("32_ic")
    assert main(["solve", str(f), "--experiment", "1003", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "optimal" and len(d["tour"]) == 32


@pytest.mark.parametrize("method", ["pulp", "shaking", "heuristic"])
def test_solve_methods(data_dir: Path, method: str, capsys: pytest.CaptureFixture[str]):
    """Every method can be chosen on the command line."""
    f = data_dir / "typed" / "tiny" / "tiny_09.json"
    assert main(["solve", str(f), "--method", method, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["method"] == method and len(d["tour"]) == len(json.loads(f.read_text())["items"])


@pytest.mark.parametrize(
    "args, words",
    [
        (["solve", "/nonexistent/p.json"], "cannot read"),
        (["solve", "{csv}"], "choose one with --experiment"),
        (["solve", "{csv}", "--experiment", "5"], "Experiment 5 not in file"),
        (["solve", "{tiny}", "--time-limit", "-3"], "positive number of seconds"),
        (["solve", "{tiny}", "--method", "nope"], "invalid choice"),
        (["solve", "{chess}", "--method", "shaking"], "exceed the limit"),
        (["solve", "{tiny}", "--method", "pulp", "--solver", "NOPE"], "NOPE"),
        (["solve", "{bad}"], "unknown format version"),
    ],
)
def test_bad_input_exits_2(data_dir: Path, tmp_path: Path, args: list[str], words: str,
                           capsys: pytest.CaptureFixture[str]):
    """Bad input: a clear message on stderr naming the problem, exit code 2, nothing on stdout."""
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "arrange-problem/9", "start": [0, 0], "items": [], "placeholders": []}')
    subs = {"{csv}": str(author_csv("32_ic")),
            "{tiny}": str(data_dir / "typed" / "tiny" / "tiny_01.json"),
            "{chess}": str(data_dir / "typed" / "chess" / "chess_01.json"), "{bad}": str(bad)}
    argv = [subs.get(a, a) for a in args]
    with pytest.raises(SystemExit) as e:
        raise SystemExit(main(argv))
    assert e.value.code == 2
    cap = capsys.readouterr()
    assert words in cap.err and cap.out == ""


@pytest.mark.parametrize("args, words", [
    (["pack", "--objects", "100"], "--objects 100: expected an integer in [8, 30], got 100 (packing.Config.n_objects)"),
    (["pack", "--resort", "13"], "--resort 13: expected an integer in [0, 12]"),
    (["pack", "--resort", "2", "--classes", "1"], "--resort 2: 2 objects in compartments of another class need at "
                                                  "least 2 classes"),
    (["conveyor", "--groups", "9"], "--groups 9: expected an integer in [1, 6], got 9 (conveyor.Config.n_sections)"),
])
def test_bad_demo_flags_are_named_as_flags(tmp_path: Path, args: list[str], words: str,
                                           capsys: pytest.CaptureFixture[str]):
    """A scene setting out of range is reported by its flag and value (the configuration field beside it):
    exit 2, nothing written."""
    out = tmp_path / "run"
    assert main([*args, "--out", str(out), "--quiet"]) == 2
    cap = capsys.readouterr()
    assert f"arrange {args[0]}: {words}" in cap.err and cap.out == ""
    assert not out.exists()


@pytest.mark.parametrize("args, named, unknown", [
    (["conveyor", "--resort", "2"], "arrange conveyor", "--resort 2"),
    (["batch", "pack", "--seeds", "0", "--bogus"], "arrange batch pack", "--bogus"),
])
def test_an_unknown_flag_is_named_by_its_command(tmp_path: Path, args: list[str], named: str, unknown: str,
                                                 capsys: pytest.CaptureFixture[str]):
    """A flag the command does not take: the error and the usage are the command's (argparse alone names the
    top level, "arrange: error", with its usage); exit 2, nothing written."""
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as e:
        main([*args, "--out", str(out)])
    cap = capsys.readouterr()
    assert e.value.code == 2 and f"{named}: error: unrecognized arguments: {unknown}" in cap.err
    assert f"usage: {named}" in cap.err and not out.exists()


def test_progress_in_a_log_is_plain_lines(capsys: pytest.CaptureFixture[str]):
    """With stderr not a terminal, progress is a few whole lines: stages, every tenth move, misses, the last."""
    from types import SimpleNamespace

    from arrange.cli import _Progress

    p = _Progress(quiet=False, tty=False)
    p.stage("execute")
    for k in range(1, 24):
        p.move(k, 23, SimpleNamespace(outcome="dropped" if k == 7 else "placed", type="wp", slot="e2"))
    p.close()
    err = capsys.readouterr().err
    assert "\r" not in err
    assert err.splitlines() == ["  execute", "  move 7: wp -> e2 dropped", "  moves 10/23, 1 not placed",
                                "  moves 20/23, 1 not placed", "  moves 23/23, 1 not placed"]


def test_progress_on_a_terminal_redraws_one_line_and_quiet_is_silent(capsys: pytest.CaptureFixture[str]):
    """On a terminal the bar is redrawn in place and ends with a newline; --quiet writes nothing."""
    from types import SimpleNamespace

    from arrange.cli import _Progress

    p = _Progress(quiet=False, tty=True)
    for k in range(1, 4):
        p.move(k, 3, SimpleNamespace(outcome="placed"))
    p.close()
    err = capsys.readouterr().err
    assert err.count("\r") == 3 and err.endswith("3/3\n")
    q = _Progress(quiet=True, tty=False)
    q.stage("solve")
    q.move(1, 1, SimpleNamespace(outcome="dropped"))
    q.close()
    assert capsys.readouterr().err == ""
