"""Rearrangement benchmark, demo part: the chess demo from real games' positions and re-sorted trays, end to end.

    .venv/bin/python benchmarks/rearrange_demos.py [--seeds 3] [--resort-seeds 10] [--workers 2] [--games N]
                                                   [--random N] [--dense-seeds N]

Every game of data/rearrange/games (PGN, replayed with the `chess` package) is run in both directions -- reset
(`arrange chess --from GAME.pgn`: the final position on the board, the captured pieces in storage, to the start)
and set-up (`--from` the start `--target` the final position: the surplus pieces end in storage) -- with each
seed; the start set up from storage (`--from empty`) and put away into it (`--from start --target empty`) with
each seed; and `arrange pack --resort 3` with each re-sort seed. `--random N` adds N positions reached by
seeded random legal play (`random_position`: unlike the famous games', most of their pieces stand on squares
of other pieces, captured ones anywhere), in both directions. `--dense-seeds N` adds crowded trays with each of N
seeds: 12 objects of 2 classes with 3 to 7 of them out of class (most compartments full, the cells beside a pick
held), and of 4 classes with 6, 9 and 12 out of class. Per run: correct (perception and ground truth), wall
time, moves placed, tour cost against the greedy baseline, buffer moves (moves of an object that moves again
later), and the arm's simulated time against the time the tour predicts ((legs + moves x pick_cost) at the
calibrated speed, see benchmarks/pick_cost.md). Writes benchmarks/rearrange_demos.md (and .json).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import random
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from arrange import datasets  # noqa: E402
from arrange.problem import write_text_atomic  # noqa: E402
from arrange.scenes.chess import EMPTY_FEN, START_FEN, position_of_pgn  # noqa: E402
from arrange.scenes.rig import (  # noqa: E402
    BOARD_PICK_COST,
    BOARD_SECONDS_PER_M,
    TRAY_PICK_COST,
    TRAY_SECONDS_PER_M,
)
from arrange.solver.params import DEMO_NODE_LIMIT, DEMO_TIME_LIMIT  # noqa: E402

TARGET_WALL = 90.0  # s, the most a 32-piece run may take


@dataclass(frozen=True)
class Run:
    """One demo run's outcome."""

    name: str
    demo: str
    seed: int
    correct: bool
    perceived: bool
    truth: bool
    wall: float
    moves: int
    placed: int
    buffer_moves: int
    cost: float
    greedy: float
    status: str
    solve_s: float
    sim_s: float
    predicted_s: float
    error: str


def _one(job: tuple[str, str, int, dict[str, object]]) -> Run:
    from arrange.pipeline import run_demo
    from arrange.record import combined
    from arrange.runs import DemoConfig, buffer_moves

    name, demo, seed, kw = job
    t0 = time.perf_counter()
    r = run_demo(DemoConfig(demo=demo, seed=seed, **kw))  # type: ignore[arg-type]
    wall = time.perf_counter() - t0
    ct = combined(r)
    buffers = buffer_moves(r)
    placed = sum(m.outcome == "placed" for m in r.moves)
    sim = sum(m.sim_seconds for m in r.moves)
    cost = ct.cost if ct is not None else math.nan
    v = r.verdict
    return Run(name, demo, seed, r.correct, bool(v and v.perceived.correct), bool(v and v.ground_truth.correct),
               wall, len(r.moves), placed, buffers, cost, ct.greedy_cost if ct is not None else math.nan,
               ct.status if ct is not None else "-", r.timings.get("solve", 0.0), sim,
               cost * (BOARD_SECONDS_PER_M if demo == "chess" else TRAY_SECONDS_PER_M),
               r.error)


def random_position(k: int) -> str:
    """The board after 20-80 plies of seeded random legal play from the start (position k): at each ply a
    capture when one is legal with probability 0.3, else any legal move, never a promotion (the 32-piece set
    holds every position); the game stops early at its end."""
    import chess

    rng = random.Random(k)
    board = chess.Board()
    for _ in range(rng.randint(20, 80)):
        moves = [m for m in board.legal_moves if not m.promotion]
        if not moves:
            break
        captures = [m for m in moves if board.is_capture(m)]
        board.push(rng.choice(captures if captures and rng.random() < 0.3 else moves))
    return board.board_fen()


DIRECTIONS = ("reset", "set-up", "storage")
GAME_RUNS = ("reset", "set-up")  # name endings of the runs from a game's position


DENSE = ((2, (3, 4, 5, 6, 7)), (4, (6, 9, 12)))  # crowded trays: (classes, objects out of class) of 12 objects


def jobs(seeds: int, resort_seeds: int, games: int | None, kinds: tuple[str, ...] = DIRECTIONS,
         randoms: int = 0, dense_seeds: int = 0) -> list[tuple[str, str, int, dict[str, object]]]:
    files = sorted(datasets.path("rearrange", "games").glob("*.pgn"))[:games]
    positions = [(f.stem, position_of_pgn(f.read_text(encoding="utf-8"), f.name)) for f in files]
    positions += [(f"random_{k}", random_position(k)) for k in range(randoms)]
    out: list[tuple[str, str, int, dict[str, object]]] = []
    for stem, final in positions:
        for s in range(seeds):
            if "reset" in kinds:
                out.append((f"{stem} reset", "chess", s, {"from_position": final, "target": START_FEN}))
            if "set-up" in kinds:
                out.append((f"{stem} set-up", "chess", s, {"from_position": START_FEN, "target": final}))
    if "storage" in kinds:
        for s in range(seeds):
            out.append(("start from storage", "chess", s, {"from_position": EMPTY_FEN, "target": START_FEN}))
            out.append(("start into storage", "chess", s, {"from_position": START_FEN, "target": "empty"}))
    for s in range(resort_seeds):
        out.append(("pack resort 3", "pack", s, {"resort": 3}))
    for classes, counts in DENSE:
        for k in counts:
            for s in range(dense_seeds):
                out.append((f"pack {classes} classes resort {k}", "pack", s, {"n_classes": classes, "resort": k}))
    return out


def table(runs: list[Run], wall: float, workers: int, command: str = "") -> str:
    chess = [r for r in runs if r.demo == "chess"]
    games = [r for r in chess if r.name.endswith(GAME_RUNS)]
    pack = [r for r in runs if r.name == "pack resort 3"]
    dense = [r for r in runs if r.demo == "pack" and r not in pack]
    real = {r.name.split()[0] for r in games if not r.name.startswith("random_")}
    rand = {r.name.split()[0] for r in games} - real
    storage = [r for r in chess if r not in games]
    parts = []
    if real:
        parts.append(f"{len(real)} games (data/rearrange/games)")
    if rand:
        parts.append(f"{len(rand)} positions of seeded random legal play (`random_position`)")
    what = []
    if parts:
        what.append(f"Chess: {' and '.join(parts)}, reset to the start and set up from the start, each with seeds "
                    f"{sorted({r.seed for r in games})}.")
    if storage:
        what.append(f"The start set up from storage (an empty board) and put away into it, seeds "
                    f"{sorted({r.seed for r in storage})}.")
    if pack:
        what.append(f"Pack: `--resort 3`, seeds {sorted({r.seed for r in pack})}.")
    if dense:
        what.append("Crowded trays: 12 objects, " + "; ".join(
            f"{c} classes with `--resort` {', '.join(map(str, ks))}" for c, ks in DENSE)
            + f", seeds {sorted({r.seed for r in dense})}.")
    lines = ["# Rearrangement demos, end to end", "",
             " ".join(what) + " "
             f"pick_cost {BOARD_PICK_COST} m on the board (benchmarks/pick_cost_board.md), {TRAY_PICK_COST} m in the "
             "tray (benchmarks/pick_cost_tray.md), solver `mip` with the demos' limits per solve: "
             f"{DEMO_NODE_LIMIT} branch-and-bound nodes per phase (a plan that limit stops is the same on every "
             f"run), {DEMO_TIME_LIMIT:g} s as a cap. "
             f"{workers} runs at a time on 2 shared cores, so wall times include waiting for the other run.", ""]
    for label, group in (("chess reset", [r for r in chess if r.name.endswith("reset")]),
                         ("chess set-up", [r for r in chess if r.name.endswith("set-up")]),
                         ("chess start from storage", [r for r in chess if r.name.endswith("from storage")]),
                         ("chess start into storage", [r for r in chess if r.name.endswith("into storage")]),
                         ("pack resort 3", pack), ("pack, crowded trays", dense)):
        if not group:
            continue
        walls = [r.wall for r in group]
        lines += [f"## {label}", "",
                  f"- correct (perception and ground truth): {sum(r.correct for r in group)} / {len(group)}",
                  f"- wall per run: median {statistics.median(walls):.1f} s, max {max(walls):.1f} s "
                  f"(runs over {TARGET_WALL:.0f} s: {sum(w > TARGET_WALL for w in walls)})",
                  f"- solve per run: median {statistics.median(r.solve_s for r in group):.1f} s, max "
                  f"{max(r.solve_s for r in group):.1f} s",
                  f"- moves per run: mean {statistics.mean(r.moves for r in group):.1f}, buffer moves in all "
                  f"{sum(r.buffer_moves for r in group)}; solver status: "
                  + ", ".join(f"{s} {sum(r.status == s for r in group)}" for s in sorted({r.status for r in group})),
                  f"- tour against greedy: "
                  f"{100 * statistics.mean((r.cost - r.greedy) / r.greedy for r in group):+.2f} % on average", ""]
        if group is dense:
            names = list(dict.fromkeys(r.name for r in group))
            counts = {n: (sum(r.correct for r in group if r.name == n), sum(r.name == n for r in group)) for n in names}
            lines[-1:] = ["- correct by tray: " + ", ".join(
                f"{n.removeprefix('pack ').replace(' resort', ', resort')}: {ok} / {k}"
                for n, (ok, k) in counts.items()), ""]
    lines += ["## Every run", "",
              "| run | seed | correct | wall s | moves (placed) | buffer moves | tour m | greedy m | solve s | "
              "arm s | predicted s | error |", "|---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---|"]
    for r in runs:
        ok = "yes" if r.correct else "NO"
        lines.append(f"| {r.name} | {r.seed} | {ok} | {r.wall:.1f} | {r.moves} ({r.placed}) | "
                     f"{r.buffer_moves} | {r.cost:.3f} | {r.greedy:.3f} | {r.solve_s:.1f} | {r.sim_s:.1f} | "
                     f"{r.predicted_s:.1f} | {r.error[:60]} |")
    pred = np.array([r.predicted_s for r in runs if r.placed == r.moves and r.moves])
    meas = np.array([r.sim_s for r in runs if r.placed == r.moves and r.moves])
    if len(pred) > 1:
        err = np.abs(pred - meas) / meas
        lines += ["", "## The tour's cost predicts the arm's time", "",
                  f"Over the {len(pred)} runs where every move was placed: correlation of predicted and simulated arm "
                  f"time {float(np.corrcoef(pred, meas)[0, 1]):.3f}, mean absolute error "
                  f"{100 * float(err.mean()):.1f} %, "
                  f"max {100 * float(err.max()):.1f} % (predicted = tour cost x {BOARD_SECONDS_PER_M} s/m on the "
                  f"board, x {TRAY_SECONDS_PER_M} s/m in the tray; the cost holds {BOARD_PICK_COST} m, "
                  f"{TRAY_PICK_COST} m per move)."]
    lines += ["", f"Machine: {platform.machine()}, Python {platform.python_version()}; the whole benchmark "
              f"{wall:.0f} s.",
              "", f"Reproduce: `.venv/bin/python benchmarks/rearrange_demos.py{command}` (or `benchmarks/rearrange.py "
              f"--part demo{' --' + command if command else ''}`).", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="seeds per game and direction (default 3)")
    ap.add_argument("--resort-seeds", type=int, default=10, help="pack --resort 3 seeds (default 10)")
    ap.add_argument("--games", type=int, default=None, help="only the first N games")
    ap.add_argument("--workers", type=int, default=2, help="runs at a time (default 2)")
    ap.add_argument("--directions", nargs="+", choices=DIRECTIONS, default=list(DIRECTIONS),
                    help="which chess runs: from a game's position (reset), to it (set-up), from and into storage "
                         "(storage); default all")
    ap.add_argument("--random", type=int, default=0, metavar="N",
                    help="also N positions of seeded random legal play, in the directions reset and set-up")
    ap.add_argument("--dense-seeds", type=int, default=0, metavar="N",
                    help="also crowded trays (12 objects, 2 classes --resort 3..7, 4 classes --resort 6, 9, 12), "
                         "N seeds each")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "rearrange_demos.md"))
    args = ap.parse_args(argv)
    todo = jobs(args.seeds, args.resort_seeds, args.games, tuple(args.directions), args.random, args.dense_seeds)
    given = list(sys.argv[1:] if argv is None else argv)
    command = "".join(f" {a}" for a in given)
    t0 = time.perf_counter()
    runs: list[Run] = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for r in pool.map(_one, todo):
            runs.append(r)
            print(f"{r.name} seed {r.seed}: correct {r.correct}, {r.wall:.1f} s, {r.moves} moves, "
                  f"{r.buffer_moves} buffer, {r.status}", flush=True)
            # the table so far after every run, so that a stopped benchmark keeps what it measured
            text = table(runs, time.perf_counter() - t0, args.workers, command)
            if len(runs) < len(todo):
                text += f"\nPartial: {len(runs)} of {len(todo)} runs so far.\n"
            write_text_atomic(Path(args.out), text)
            write_text_atomic(Path(args.out).with_suffix(".json"), json.dumps([asdict(r) for r in runs], indent=0))
    print(text)
    return 0 if all(r.correct for r in runs) else 1


if __name__ == "__main__":
    raise SystemExit(main())
