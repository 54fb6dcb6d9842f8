"""Demo benchmark: seeded runs of the chess, packing and conveyor demos end to end, no frames.

Per run: final state correct (perception and ground truth both), wall time and its split (render,
perceive, solve, execute), tour length against greedy's. The table is rewritten after every run, so an
interrupted benchmark still leaves its figures.

    .venv/bin/python benchmarks/demos.py                      # 10 seeds of each demo, writes demos.md
    .venv/bin/python benchmarks/demos.py --seeds 3 --demos chess --no-write
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from arrange.pipeline import run_demo
from arrange.record import combined
from arrange.runs import DemoConfig
from arrange.solver.params import DEMO_NODE_LIMIT, DEMO_TIME_LIMIT

OUT = Path(__file__).with_suffix(".md")
ROWS = Path(__file__).with_suffix(".json")  # the rows behind the table, so that demos can be rerun one at a time
STAGES = ("render", "perceive", "solve", "execute")


@dataclass(frozen=True)
class Row:
    """One run's figures."""

    demo: str
    seed: int
    correct: bool
    perceived_ok: bool
    truth_ok: bool
    moves: int
    placed: int
    repairs: int
    wall: float
    split: dict[str, float]
    cost: float
    greedy: float
    status: str
    note: str


def run_one(demo: str, seed: int, time_limit: float) -> Row:
    cfg = DemoConfig(demo=demo, seed=seed, time_limit=time_limit)
    t0 = time.perf_counter()
    r = run_demo(cfg)
    wall = time.perf_counter() - t0
    ct = combined(r)
    v = r.verdict
    problems = [] if v is None or v.correct else [*v.perceived.problems, *v.ground_truth.problems]
    note = r.error or "; ".join(problems)[:160]
    return Row(demo, seed, r.correct, bool(v and v.perceived.correct), bool(v and v.ground_truth.correct),
               len(r.moves), sum(m.outcome == "placed" for m in r.moves), len([x for x in r.rounds if x.round > 0]),
               wall, {k: r.timings.get(k, 0.0) for k in STAGES}, ct.cost if ct else float("nan"),
               ct.greedy_cost if ct else float("nan"), ct.status if ct else "-", note)


def table(rows: list[Row], planned: dict[str, int], seconds: float) -> str:
    lines = ["# Demo benchmark", "",
             "Each run: sample the scene from its seed, perceive (overhead RGB-D, no ground truth), solve (exact",
             f"MIP, the demos' limits per solve: {DEMO_NODE_LIMIT} nodes, {DEMO_TIME_LIMIT:g} s as a cap), execute "
             "with finger grasps, perceive the final state, verify it against",
             "the target by perception and by ground truth (both must agree), up to 2 repair rounds.",
             "No frames rendered. Demos at their defaults: chess = full 32-piece standard start; packing = 12 objects",
             "of 4 classes; conveyor = 12 objects, 4 classes, 3 belt stops.", "",
             f"Machine: {platform.machine()}, 2 cores shared with other work, Python {platform.python_version()}; "
             f"{sum(r.wall for r in rows):.0f} s of runs in the table (last invocation {seconds:.0f} s).", "",
             "| demo | runs | correct | median wall s | max wall s | render s | perceive s | solve s | execute s | "
             "tour / greedy | moves placed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for demo in ("chess", "pack", "conveyor"):
        rs = [r for r in rows if r.demo == demo]
        if not rs:
            continue
        ok = sum(r.correct for r in rs)
        med = {k: statistics.median(r.split[k] for r in rs) for k in STAGES}
        ratio = statistics.mean(r.cost / r.greedy for r in rs if r.greedy > 0)
        runs = f"{len(rs)}" + (f" (of {planned[demo]} planned)" if planned.get(demo, len(rs)) > len(rs) else "")
        lines.append(f"| {demo} | {runs} | {ok}/{len(rs)} | {statistics.median(r.wall for r in rs):.1f} | "
                     f"{max(r.wall for r in rs):.1f} | {med['render']:.2f} | {med['perceive']:.2f} | "
                     f"{med['solve']:.2f} | {med['execute']:.1f} | {ratio:.3f} | "
                     f"{sum(r.placed for r in rs)}/{sum(r.moves for r in rs)} |")
    lines += ["", "Stage times are medians over the runs; tour / greedy is the mean ratio of the tour length to "
              "greedy's.",
              "", "## Runs", "",
              "| demo | seed | correct | perception | ground truth | placed / moves | repairs | wall s | tour m | "
              "greedy m | status | note |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r.demo} | {r.seed} | {'yes' if r.correct else 'no'} | {'ok' if r.perceived_ok else 'wrong'} "
                     f"| {'ok' if r.truth_ok else 'wrong'} | {r.placed}/{r.moves} | {r.repairs} | {r.wall:.1f} | "
                     f"{r.cost:.3f} | {r.greedy:.3f} | {r.status} | {r.note.replace('|', '/')} |")
    lines += ["", "Reproduce: `.venv/bin/python benchmarks/demos.py` (or `--seeds N --demos chess pack`).", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 of each demo (default 10)")
    ap.add_argument("--demos", nargs="+", default=["chess", "pack", "conveyor"], choices=["chess", "pack",
                                                                                            "conveyor"])
    ap.add_argument("--time-limit", type=float, default=DEMO_TIME_LIMIT,
                    help=f"solver time cap per solve (default {DEMO_TIME_LIMIT:g} s; the demos' node limit holds too)")
    ap.add_argument("--no-write", action="store_true", help="print the table instead of writing demos.md")
    ap.add_argument("--keep", action="store_true",
                    help="keep the rows of the other demos from demos.json (rerun only --demos)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows: list[Row] = []
    planned = dict.fromkeys(args.demos, args.seeds)
    if args.keep and ROWS.exists():
        old = [Row(**d) for d in json.loads(ROWS.read_text())]
        rows = [r for r in old if r.demo not in args.demos]
        for r in rows:
            planned[r.demo] = planned.get(r.demo, 0) + 1
    for demo in args.demos:
        for seed in range(args.seeds):
            row = run_one(demo, seed, args.time_limit)
            rows.append(row)
            verdict = "correct" if row.correct else "NOT correct"
            print(f"{demo} seed {seed}: {verdict}, {row.placed}/{row.moves} placed, {row.wall:.1f} s, "
                  f"tour {row.cost:.3f} m vs greedy {row.greedy:.3f} m {row.note}", flush=True)
            if not args.no_write:
                OUT.write_text(table(rows, planned, time.perf_counter() - t0))
                ROWS.write_text(json.dumps([asdict(r) for r in rows], indent=1) + "\n")
    text = table(rows, planned, time.perf_counter() - t0)
    if args.no_write:
        print(text)
    else:
        OUT.write_text(text)
        print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
