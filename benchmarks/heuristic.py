"""Benchmark of the heuristic solver: gap to the earlier study's published optima, and large generated instances.

For each author size (100, 200, 300 pairs; `--limit` takes the first k instances) it prints and writes the
mean, median and max gap of the heuristic tour to the published `best_cost` (solved to a 1e-4 relative gap,
so a slightly negative gap is possible), the run times, and the ratio of the mean time to the study's mean
Gurobi time. For `--generated` sizes it makes uniform random single-type instances (seeded) and reports
cost, improvement over greedy and time. Results go to benchmarks/heuristic.md.

    .venv/bin/python benchmarks/heuristic.py --sizes 100 200 300 --limit 20 --generated 1000 2000
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arrange.problem import Item, Placeholder, Problem, load_author_all, write_text_atomic
from arrange.solver.check import check
from arrange.solver.greedy import greedy_tour
from arrange.solver.heuristic import HeuristicParams, heuristic_solution
from arrange.solver.localsearch import HAVE_NUMBA

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "author_jra"
OUT = ROOT / "benchmarks" / "heuristic.md"


@dataclass(frozen=True)
class Row:
    """One instance's outcome."""

    name: str
    n: int
    cost: float
    greedy: float
    reference: float  # published optimum, nan for generated instances
    seconds: float
    cpu_seconds: float
    gurobi_seconds: float

    @property
    def gap_pct(self) -> float:
        return 100.0 * (self.cost / self.reference - 1.0)


def published(size: int) -> dict[int, tuple[float, float]]:
    """experiment_id -> (best_cost, Gurobi seconds) of the earlier study."""
    path = DATA / "gurobi_results" / f"updated_experiment_n_{size}_results.csv"
    with path.open(newline="") as f:
        return {int(r["experiment_id"]): (float(r["best_cost"]), float(r["dt"])) for r in csv.DictReader(f)}


def run_one(p: Problem, name: str, seed: int, time_limit: float | None, params: HeuristicParams,
            reference: float, gurobi_s: float) -> Row:
    c0 = time.process_time()
    sol = heuristic_solution(p, seed=seed, time_limit=time_limit, params=params)
    cpu = time.process_time() - c0
    res = check(p, sol.tour)
    if not res.feasible:
        raise SystemExit(f"{name}: infeasible heuristic tour: {res.errors}")
    greedy = check(p, greedy_tour(p)).cost
    return Row(name, p.n_items, res.cost, greedy, reference, sol.seconds, cpu, gurobi_s)


def generated(n: int, seed: int) -> Problem:
    """n items and n placeholders uniform in the unit square, start = end = (0, 0), like the study's sets."""
    rng = np.random.default_rng(np.random.SeedSequence([n, seed]))
    xy = rng.uniform(0.0, 1.0, (2 * n, 2))
    items = tuple(Item((float(x), float(y))) for x, y in xy[:n])
    places = tuple(Placeholder((float(x), float(y))) for x, y in xy[n:])
    return Problem(items, places, (0.0, 0.0), (0.0, 0.0), f"uniform_{n}_{seed}")


def summary_author(size: int, rows: list[Row], g_mean: float) -> str:
    """One table row; `g_mean` is the study's mean Gurobi time over the whole size (the issue's yardstick)."""
    gaps = [r.gap_pct for r in rows]
    ts = [r.seconds for r in rows]
    cpu = statistics.fmean(r.cpu_seconds for r in rows)
    greedy = statistics.fmean(100.0 * (r.greedy / r.reference - 1.0) for r in rows)
    return (
        f"| {size} | {len(rows)} | {statistics.fmean(gaps):.4f} | {statistics.median(gaps):.4f} | {max(gaps):.4f} "
        f"| {sum(g > 0.1 for g in gaps)} | {statistics.fmean(ts):.3f} | {statistics.median(ts):.3f} | {max(ts):.3f} "
        f"| {cpu:.3f} | {g_mean:.3f} | {statistics.fmean(ts) / g_mean:.3f} | {cpu / g_mean:.3f} | {greedy:.1f} |"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[100, 200, 300], help="author sizes (100, 200, 300)")
    ap.add_argument("--limit", type=int, default=None, help="first k instances per size (default: all 100)")
    ap.add_argument("--generated", type=int, nargs="*", default=[], help="sizes of generated instances, e.g. 1000 2000")
    ap.add_argument("--generated-count", type=int, default=2, help="generated instances per size")
    ap.add_argument("--time-limit", type=float, default=None, help="wall-time cap per author instance (s)")
    ap.add_argument("--generated-time-limit", type=float, default=50.0, help="wall-time cap per generated instance")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=OUT, help="markdown table to write ('-' for none)")
    args = ap.parse_args(argv)
    params = HeuristicParams()

    # compile the kernels once, outside the timings
    heuristic_solution(generated(20, 0), params=HeuristicParams(rounds=10))

    lines_author: list[str] = []
    per_instance: list[str] = []
    for size in args.sizes:
        ref = published(size)
        probs = load_author_all(DATA / f"experimental_n_{size}_data.csv")
        exps = sorted(probs)[: args.limit]
        rows = []
        for e in exps:
            best, dt = ref[e - 1000]
            r = run_one(probs[e], f"n{size}#{e}", args.seed, args.time_limit, params, best, dt)
            rows.append(r)
            print(f"{r.name}: cost {r.cost:.6f} published {best:.6f} gap {r.gap_pct:+.4f}% "
                  f"time {r.seconds:.3f}s cpu {r.cpu_seconds:.3f}s (Gurobi {dt:.2f}s)", flush=True)
            if r.gap_pct < -1e-7:
                per_instance.append(f"- {r.name}: heuristic {r.cost:.9f} < published {best:.9f}")
        line = summary_author(size, rows, statistics.fmean(dt for _, dt in ref.values()))
        print(line, flush=True)
        lines_author.append(line)

    lines_gen: list[str] = []
    for n in args.generated:
        for k in range(args.generated_count):
            p = generated(n, k)
            r = run_one(p, p.name, args.seed, args.generated_time_limit, params, float("nan"), float("nan"))
            line = (f"| {p.name} | {n} | {r.cost:.4f} | {r.greedy:.4f} | {100 * (1 - r.cost / r.greedy):.1f} "
                    f"| {r.seconds:.1f} | {r.cpu_seconds:.1f} |")
            print(line, flush=True)
            lines_gen.append(line)

    if str(args.out) != "-":
        doc = [
            "# Heuristic solver benchmark",
            "",
            f"Command: `{' '.join(['.venv/bin/python', 'benchmarks/heuristic.py', *(argv or sys.argv[1:])])}`",
            "",
            f"Machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
            f"numba kernels: {'yes' if HAVE_NUMBA else 'no (plain Python)'}; one thread; seed {args.seed}; "
            f"default `HeuristicParams` ({params}).",
            "",
            f"Load average at the end of the run (2 cores, shared): {' '.join(f'{x:.1f}' for x in os.getloadavg())};",
            "times are wall-clock and grow with the load.",
            "",
        ]
        if lines_author:
            doc += [
                "## Author sets: gap to the published optimum",
                "",
                "Gap = heuristic cost / published `best_cost` - 1, in %; the published values were solved to a",
                "1e-4 relative gap, so a negative gap means a cheaper tour than published. `>0.1%` counts",
                "instances above 0.1 %. Gurobi = the study's mean run time over all 100 instances of the size",
                "(22-core laptop); time ratio = heuristic mean wall time / Gurobi mean; CPU ratio the same with",
                "the heuristic's CPU time (less sensitive to other load on the machine).",
                "",
                "| pairs | instances | mean gap % | median gap % | max gap % | >0.1% | mean s | median s | max s "
                "| mean CPU s | Gurobi mean s | time ratio | CPU ratio | greedy gap % |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
                *lines_author,
                "",
            ]
            if per_instance:
                doc += ["Tours cheaper than published:", "", *per_instance, ""]
        if lines_gen:
            doc += [
                "## Generated instances (uniform in the unit square, start = end = (0, 0))",
                "",
                f"Wall-time cap {args.generated_time_limit:g} s per instance.",
                "",
                "| instance | pairs | cost | greedy | better than greedy % | seconds | CPU s |",
                "|---|---|---|---|---|---|---|",
                *lines_gen,
                "",
            ]
        doc.append(f"Written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.")
        write_text_atomic(args.out, "\n".join(doc) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
