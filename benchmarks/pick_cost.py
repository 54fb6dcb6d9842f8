"""Calibrate `pick_cost` from the simulated Panda, and check how well a tour's cost predicts the arm's time.

Each executed move takes simulated time t = a + b * d, where d is the travel of its legs (from where the arm was
to the pick, then to the place) and a is the fixed time of approaching, gripping, lifting, lowering, releasing
and retreating. Fitted by least squares over the moves of seeded demo runs: 1 / b is the arm's speed
equivalent (m/s), a / b the fixed time as metres of travel -- the `pick_cost` of the rearrangement problems
(`arrange.scenes.rig.PICK_COST`). Then, per run, the tour predicts the arm's time as
(legs + moves * pick_cost) * b, compared with the moves' measured simulated time.

On a board (chess from a position: pieces move a few squares, or between the board and the storage area) a move
takes longer than that fit says, the arm accelerating and braking within short legs; `--board K` fits the same
model over K games' reset and set-up runs (seed 0), `arrange.scenes.rig.BOARD_PICK_COST`, written to
pick_cost_board.md. In a tray re-sort (`pack --resort 3`: objects picked out of compartments and put into others)
moves are shorter than a scatter's too; `--tray K` fits over K seeds of it, `arrange.scenes.rig.TRAY_PICK_COST`,
written to pick_cost_tray.md.

    .venv/bin/python benchmarks/pick_cost.py                 # 3 chess, 3 pack, 2 conveyor runs; writes pick_cost.md
    .venv/bin/python benchmarks/pick_cost.py --runs 1 --no-write
    .venv/bin/python benchmarks/pick_cost.py --board 3       # 3 games from a position; writes pick_cost_board.md
    .venv/bin/python benchmarks/pick_cost.py --tray 8        # 8 tray re-sorts; writes pick_cost_tray.md
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arrange.pipeline import run_demo
from arrange.problem import write_text_atomic
from arrange.runs import DemoConfig, DemoResult
from arrange.scenes.rig import BOARD_PICK_COST, PICK_COST, TRAY_PICK_COST

HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class MoveTime:
    """One placed move: the travel of its legs (m) and its simulated time (s)."""

    run: str
    legs: float
    seconds: float


def move_times(result: DemoResult, name: str) -> list[MoveTime]:
    """The placed moves of a run's main rounds with their leg lengths, recomputed from the rounds' tours."""
    out = []
    slots = result.spec.slots
    moves = iter(result.moves)
    for rnd in result.rounds:
        here = np.asarray(rnd.problem.start, float)
        for mv in rnd.solution.tour:
            rec = next(moves, None)
            if rec is None:
                return out
            pick = np.asarray(rnd.problem.items[mv.item].pos, float)
            slot = slots[rnd.slot_indices[mv.placeholder]]
            place = np.asarray(slot.pos[:2], float)
            legs = float(np.linalg.norm(pick - here) + np.linalg.norm(place - pick))
            if rec.outcome == "placed" and rnd.round == 0:
                out.append(MoveTime(name, legs, rec.sim_seconds))
            here = place
    return out


def fit(times: list[MoveTime]) -> tuple[float, float, float]:
    """Least squares t = a + b d over the moves: (a, b, R^2)."""
    d = np.array([m.legs for m in times])
    t = np.array([m.seconds for m in times])
    A = np.stack([np.ones_like(d), d], axis=1)
    (a, b), *_ = np.linalg.lstsq(A, t, rcond=None)
    pred = a + b * d
    r2 = 1.0 - float(((t - pred) ** 2).sum() / ((t - t.mean()) ** 2).sum())
    return float(a), float(b), r2


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="seeds per demo (chess, pack; conveyor gets one fewer)")
    ap.add_argument("--no-write", action="store_true", help="print only, do not write pick_cost.md")
    ap.add_argument("--board", type=int, default=0, metavar="K",
                    help="instead: fit over K games' chess reset and set-up runs from a position (seed 0)")
    ap.add_argument("--tray", type=int, default=0, metavar="K",
                    help="instead: fit over K seeds of pack --resort 3 (objects in wrong compartments)")
    args = ap.parse_args()
    if args.board and args.tray:
        ap.error("--board and --tray: choose one")
    named: list[tuple[str, DemoConfig]] = []
    if args.tray:
        named += [(f"resort-{s}", DemoConfig(demo="pack", seed=s, resort=3)) for s in range(args.tray)]
    elif args.board:
        sys.path.insert(0, str(HERE))
        from rearrange_demos import jobs

        for name, demo, seed, kw in jobs(1, 0, args.board):
            named.append((name.replace(" ", "-"), DemoConfig(demo=demo, seed=seed, **kw)))  # type: ignore[arg-type]
    else:
        named += [(f"chess-{s}", DemoConfig(demo="chess", seed=s)) for s in range(args.runs)]
        named += [(f"pack-{s}", DemoConfig(demo="pack", seed=s)) for s in range(args.runs)]
        named += [(f"conveyor-{s}", DemoConfig(demo="conveyor", seed=s)) for s in range(max(1, args.runs - 1))]
    runs: list[tuple[str, DemoResult]] = []
    t0 = time.perf_counter()
    for name, cfg in named:
        r = run_demo(cfg)
        runs.append((name, r))
        print(f"{name}: correct {r.correct}, {len(r.moves)} moves", flush=True)
    wall = time.perf_counter() - t0
    times = [m for name, r in runs for m in move_times(r, name)]
    a, b, r2 = fit(times)
    pick_cost, speed = a / b, 1.0 / b
    per_run = []
    for name, _ in runs:
        ms = [m for m in times if m.run == name]
        if not ms:
            continue
        predicted = (sum(m.legs for m in ms) + len(ms) * pick_cost) * b
        measured = sum(m.seconds for m in ms)
        per_run.append((name, len(ms), sum(m.legs for m in ms), predicted, measured))
    pred = np.array([p for _, _, _, p, _ in per_run])
    meas = np.array([m for _, _, _, _, m in per_run])
    corr = float(np.corrcoef(pred, meas)[0, 1]) if len(per_run) > 1 else math.nan
    rel = [abs(p - m) / m for _, _, _, p, m in per_run]
    resid = [m.seconds - (a + b * m.legs) for m in times]
    if args.tray:
        what, constant, where = ("tray re-sorts (pack --resort 3: 3 objects in compartments of another class, the "
                                 "rest scattered)", f"`arrange.scenes.rig.TRAY_PICK_COST` is {TRAY_PICK_COST}",
                                 " (in a tray)")
        flag, out = f" --tray {args.tray}", "pick_cost_tray.md"
    elif args.board:
        what, constant, where = ("chess runs from a position (the pieces on the board, the rest in storage)",
                                 f"`arrange.scenes.rig.BOARD_PICK_COST` is {BOARD_PICK_COST}", " (on a board)")
        flag, out = f" --board {args.board}", "pick_cost_board.md"
    else:
        what, constant, where = "demo runs", f"`arrange.scenes.rig.PICK_COST` is {PICK_COST}", ""
        flag, out = "", "pick_cost.md"
    lines = [
        "# pick_cost: the arm's fixed time per move, as metres of travel" + where,
        "",
        f"Fit over {len(times)} placed moves of {len(runs)} {what} (main rounds): simulated time per move "
        f"t = a + b d, d = travel of its two legs.",
        "",
        "| a (s per move) | b (s per m) | speed 1/b (m/s) | pick_cost a/b (m) | R^2 | residual sd (s) |",
        "|---:|---:|---:|---:|---:|---:|",
        f"| {a:.3f} | {b:.3f} | {speed:.3f} | {pick_cost:.3f} | {r2:.3f} | {statistics.pstdev(resid):.3f} |",
        "",
        f"{constant} m (this fit rounded).",
        "",
        "## The tour's cost predicts the arm's time",
        "",
        "Predicted = (legs + moves x pick_cost) x b; measured = the moves' simulated time.",
        "",
        "| run | moves | legs (m) | predicted (s) | measured (s) | error |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    lines += [f"| {n} | {k} | {d:.2f} | {p:.1f} | {m:.1f} | {100 * (p - m) / m:+.1f} % |" for n, k, d, p, m in per_run]
    lines += ["", f"Correlation of predicted and measured time over the runs: {corr:.3f}; mean absolute error "
              f"{100 * statistics.mean(rel):.1f} %, max {100 * max(rel):.1f} %.", "",
              f"Machine: {platform.machine()}, Python {platform.python_version()}; wall {wall:.0f} s for the runs. "
              "Simulated time does not depend on the machine's load.", "",
              f"Reproduce: `.venv/bin/python benchmarks/pick_cost.py{flag}`.", ""]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        write_text_atomic(HERE / out, text)


if __name__ == "__main__":
    main()
