"""Faults during a run: the spec and its errors, the frame sanity check, and one seeded run per kind end to end
(checked by perception and by ground truth, never a "correct" on a wrong state)."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from arrange.faults import FaultSpec, parse_faults, plan_faults
from arrange.perception.sanity import frame_fault


def test_spec_parses_kinds_and_counts() -> None:
    """`kind[:count]` entries, count 1 when left out; the plan puts each fault at a move, drawn from the seed."""
    spec = parse_faults("knock:2, slip,blind")
    assert spec.counts == (("knock", 2), ("slip", 1), ("blind", 1)) and spec.total == 4
    assert spec.text() == "knock:2,slip,blind"
    a = plan_faults(spec, 12, np.random.default_rng(3))
    assert a == plan_faults(spec, 12, np.random.default_rng(3))
    assert len(a) == 4 and all(0 <= f.move < 12 for f in a) and [f.move for f in a] == sorted(f.move for f in a)
    assert not parse_faults("")


@pytest.mark.parametrize("text,words", [
    ("wobble", "unknown kind 'wobble'"),
    ("knock:-1", "expected a count in 1..20"),
    ("knock:0", "expected a count in 1..20"),
    ("knock:x", "the count must be a whole number"),
    ("knock,knock", "given twice"),
    ("knock,,slip", "empty entry"),
])
def test_bad_specs_are_named(text: str, words: str) -> None:
    """Unknown kinds, negative or zero counts, a count that is not a number, a kind twice: ValueError naming it."""
    with pytest.raises(ValueError, match=words):
        parse_faults(text)


def test_more_faults_than_moves_is_refused() -> None:
    """A run cannot have more faults than moves."""
    with pytest.raises(ValueError, match="3 faults .* only 2 moves"):
        plan_faults(FaultSpec((("knock", 3),)), 2, np.random.default_rng(0))


@pytest.mark.parametrize("args,words", [
    (["pack", "--faults", "wobble"], "unknown kind 'wobble'"),
    (["pack", "--faults", "knock:-2"], "expected a count"),
    (["chess", "--target", "4k3/8/8/8/8/8/8/4K3", "--faults", "knock:3"], "only 2 moves"),
])
def test_cli_refuses_bad_faults_with_exit_2(tmp_path: Path, args: list[str], words: str) -> None:
    """On the command line a bad --faults is bad input: exit 2, the message names it, nothing written."""
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "arrange.cli", *args, "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert words in r.stderr
    assert not out.exists()


def test_black_and_garbled_frames_are_refused() -> None:
    """A rendered scene passes the sanity check; the same frame black, or with noise for colour and depth, does
    not."""
    from arrange.pipeline import prepare
    from arrange.runs import DemoConfig
    from arrange.scenes.rig import overhead_camera
    from arrange.sim.camera import render
    from arrange.sim.scene import build
    from arrange.sim.world import World

    spec = prepare(DemoConfig(demo="pack", seed=1))
    with World() as w:
        build(w, spec)
        w.step(10)
        f = render(w, overhead_camera(320, 170))
    assert frame_fault(f) == ""
    assert frame_fault(replace(f, rgb=np.zeros_like(f.rgb))) == "black frame"
    rng = np.random.default_rng(0)
    noisy = replace(f, rgb=rng.integers(0, 256, f.rgb.shape, dtype=np.uint8),
                    depth=rng.uniform(0.5, 1.75, f.depth.shape).astype(np.float32))
    assert frame_fault(noisy).startswith("garbled frame")


def test_a_knock_leaves_objects_only_where_they_can_stand() -> None:
    """Knocks in a scene whose tray holds objects (re-sort): a knocked object lands where no wall or other body
    reaches into it, or, with no such spot, is left exactly as it was (pose to the bit) and the fault is marked
    not applied. (Rays at the footprint's centre and rim alone once let an object land across a thin wall.)"""
    from arrange.faults import Fault
    from arrange.pipeline import prepare
    from arrange.runs import DemoConfig
    from arrange.sim.bullet import pb
    from arrange.sim.faults import OVERLAP_TOL, Injector
    from arrange.sim.scene import build
    from arrange.sim.world import World

    spec = prepare(DemoConfig(demo="pack", seed=3, resort=6))
    outcomes = set()
    with World() as w:
        built = build(w, spec)
        w.step(50)
        c = w.client
        start = {b: pb.getBasePositionAndOrientation(b, physicsClientId=c) for b in built.object_ids}
        others = [pb.getBodyUniqueId(k, physicsClientId=c) for k in range(pb.getNumBodies(physicsClientId=c))]
        for seed in range(16):
            for b, (pos, orn) in start.items():
                pb.resetBasePositionAndOrientation(b, pos, orn, physicsClientId=c)
            inj = Injector((Fault("knock", 0, 0),), w, built, np.random.default_rng(seed), (), (), ())
            inj.before_move(0)
            (d,) = inj.done
            body = built.object_ids[d.object]
            if d.applied:
                depth = min((pt[8] for o in others if o != body
                             for pt in pb.getClosestPoints(body, o, 0.0, physicsClientId=c)), default=0.0)
                assert depth >= -OVERLAP_TOL, (seed, d.note, depth)
                assert d.note.startswith("pushed")
            else:
                assert pb.getBasePositionAndOrientation(body, physicsClientId=c) == start[body], seed
            outcomes.add(d.applied)
    assert outcomes == {True, False}  # both cases met by these seeds


def _run(tmp_path: Path, *args: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    from arrange.cli import main

    code = main([*args, "--out", str(tmp_path), "--quiet"])
    return code, json.loads((tmp_path / "report.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("kind,seed", [("knock", 1), ("slip", 0), ("intrude", 1), ("blind", 0)])
def test_a_reachable_fault_is_noticed_and_recovered(tmp_path: Path, kind: str, seed: int) -> None:
    """A knocked object, a slip, an intruder, a spoiled frame: noticed, re-planned, and the run ends correct by
    perception and by ground truth; the report lists the fault with when it was noticed."""
    code, doc = _run(tmp_path, "pack", "--seed", str(seed), "--faults", kind)
    fs = doc["final_state"]
    assert code == 0 and fs["perceived_correct"] and fs["ground_truth_correct"], fs["problems"]
    (f,) = doc["faults"]
    assert f["kind"] == kind and f["noticed"] is not None and f["handled"]


@pytest.mark.slow
def test_a_stolen_object_ends_in_an_honest_verdict(tmp_path: Path) -> None:
    """An object the target needs taken away: exit 1, both readings name what is missing, the rest is done."""
    code, doc = _run(tmp_path, "pack", "--seed", "0", "--faults", "steal")
    fs = doc["final_state"]
    assert code == 1 and not fs["correct"]
    assert any("not in a" in p for p in fs["problems"]["perceived"])
    assert any("not in a" in p for p in fs["problems"]["ground_truth"])
    (f,) = doc["faults"]
    assert f["kind"] == "steal" and "could not be reached" in f["handled"]
    md = (tmp_path / "report.md").read_text()
    assert "## Faults" in md and "steal" in md


@pytest.mark.slow
def test_a_piece_dropped_on_its_side_is_stood_up_and_placed(tmp_path: Path) -> None:
    """Chess, seed 1: the slip drops the king, which falls over; perception reads it lying, the arm stands it up,
    and the run ends correct by perception and ground truth, the stand-up reported as a move."""
    code, doc = _run(tmp_path, "chess", "--seed", "1", "--faults", "slip")
    fs = doc["final_state"]
    assert code == 0 and fs["perceived_correct"] and fs["ground_truth_correct"], fs["problems"]
    assert any(m["outcome"] == "stood up" for m in doc["moves"])
    assert "stood up" in (tmp_path / "report.md").read_text()


@pytest.mark.slow
def test_a_piece_dropped_on_its_head_is_turned_over_and_placed(tmp_path: Path) -> None:
    """Chess, seed 5: the slip drops a rook onto its crown; perception reads it as a rook on its head (not one
    standing), the arm lays it on its side and stands it up, and the run ends correct by both readings."""
    code, doc = _run(tmp_path, "chess", "--seed", "5", "--faults", "slip")
    fs = doc["final_state"]
    assert code == 0 and fs["perceived_correct"] and fs["ground_truth_correct"], fs["problems"]
    outcomes = [m["outcome"] for m in doc["moves"]]
    assert "laid down" in outcomes and "stood up" in outcomes
    assert outcomes.index("laid down") < outcomes.index("stood up")
    assert "on its head laid down" in (tmp_path / "report.md").read_text()


def test_a_fault_not_applied_is_never_counted_as_noticed() -> None:
    """A knock the injector could not apply left the world as it was: a notice after it (a blob planned from
    memory, a second look) is not its doing, so the report gives it no notice; an applied one keeps the first."""
    from types import SimpleNamespace

    from arrange.faults import Fault
    from arrange.pipeline import _fault_reports
    from arrange.runs import Notice
    from arrange.sim.faults import InjectedFault

    left = InjectedFault(Fault("knock", 2, 0), 2, 5.0, 3, "red_cube", None, None, "no free spot", applied=False)
    pushed = InjectedFault(Fault("knock", 4, 1), 4, 9.0, 1, "red_cube", (0, 0, 0), (0.03, 0, 0), "pushed")
    notices = [Notice(3, 7.5, "reading", "the object at (0.3, 0.2) is no longer typed"),
               Notice(5, 11.0, "move", "slot red_cube_1 is no longer free")]
    run = SimpleNamespace(injector=SimpleNamespace(done=[left, pushed]), notices=notices)
    a, b = _fault_reports(run, correct=True)  # type: ignore[arg-type]
    assert a.noticed is None and a.handled == "nothing to handle: not applied"
    assert b.noticed == notices[1] and b.handled.startswith("the round stopped there")
