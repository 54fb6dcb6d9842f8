"""Benchmark of the heuristic solver: gap to the earlier study's published optima, and large generated instances.

For each author size (100, 200, 300 pairs; `--limit` takes the first k instances) it prints and writes the
mean, median and max gap of the heuristic tour to the published `best_cost` (solved to a 1e-4 relative gap,
so a slightly negative gap is possible), the run times, and the ratio of the mean time to the study's mean
Gurobi time and to arrange's own exact mean time (the `## Size N` sections of benchmarks/author_study.md);
then the LP bound with subtour cuts for the tour (its time, its distance below the published
optimum and the certified gap (cost - bound) / cost). For `--generated` sizes it makes uniform random
single-type instances (seeded) and runs the whole `solve(..., method="heuristic")` call (tour + bound in
one time budget), reporting cost, bound, gap, improvement over greedy and the time split. `--factors`
reruns the author sizes with the default round schedule scaled (tour only): the gap-time trade-off.
Results go to benchmarks/heuristic.md.

    .venv/bin/python benchmarks/heuristic.py --sizes 100 200 300 --limit 20 --generated 1000 2000
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import re
import statistics
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from arrange.datasets import author_csv, published
from arrange.problem import Item, Placeholder, Problem, load_author_all, write_text_atomic
from arrange.solver import (
    HEURISTIC_TIME_LIMIT,
    HeuristicParams,
    HeuristicStats,
    SolveParams,
    Tour,
    check,
    heuristic_tour,
    kernels_compiled,
    lp_bound,
    solve,
)

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "heuristic.md"
EXACT = ROOT / "benchmarks" / "author_study.md"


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
    bound: float
    bound_seconds: float
    bound_complete: bool

    @property
    def gap_pct(self) -> float:
        return 100.0 * (self.cost / self.reference - 1.0)

    @property
    def certified_pct(self) -> float:
        """(cost - bound) / cost in %: what the answer itself proves."""
        return 100.0 * (self.cost - self.bound) / self.cost

    @property
    def bound_below_pct(self) -> float:
        """How far the bound lies below the published optimum, in %."""
        return 100.0 * (1.0 - self.bound / self.reference)


def exact_means(path: Path = EXACT) -> dict[int, float]:
    """Size -> arrange's exact mean solve time (s): the `| mean | ...` row of each `## Size N` section of the
    author-study results (first number = arrange). Sizes without a section are left out."""
    if not path.is_file():
        return {}
    out: dict[int, float] = {}
    size: int | None = None
    for line in path.read_text().splitlines():
        m = re.match(r"## Size (\d+)\s*$", line)
        if m:
            size = int(m.group(1))
            continue
        if size is not None and line.startswith("| mean |"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) > 1 and re.fullmatch(r"[0-9.]+", cells[1]):
                out[size] = float(cells[1])
            size = None
    return out


def run_one(p: Problem, name: str, seed: int, time_limit: float | None, params: HeuristicParams,
            reference: float, gurobi_s: float) -> Row:
    c0 = time.process_time()
    tour, seconds = timed_tour(p, seed, time_limit, params)
    cpu = time.process_time() - c0
    res = check(p, tour)
    if not res.feasible:
        raise SystemExit(f"{name}: infeasible heuristic tour: {res.errors}")
    greedy = solve(p, SolveParams(method="greedy")).cost
    lb = lp_bound(p, tour)
    if lb.bound > res.cost * (1 + 1e-9) or (reference == reference and lb.bound > reference * (1 + 1e-9)):
        raise SystemExit(f"{name}: bound {lb.bound!r} above a tour cost")
    return Row(name, p.n_items, res.cost, greedy, reference, seconds, cpu, gurobi_s, lb.bound, lb.seconds,
               lb.complete)


def timed_tour(p: Problem, seed: int, time_limit: float | None, params: HeuristicParams) -> tuple[Tour, float]:
    """The local search's tour alone (no bound) and its wall time."""
    t0 = time.perf_counter()
    tour = heuristic_tour(p, seed=seed, time_limit=time_limit, params=params)
    return tour, time.perf_counter() - t0


def run_generated(p: Problem, seed: int, time_limit: float | None) -> tuple[Row, HeuristicStats]:
    """The whole `solve(method="heuristic")` call: tour and bound within one time budget."""
    c0 = time.process_time()
    sol = solve(p, SolveParams(method="heuristic", time_limit=time_limit, seed=seed))
    cpu = time.process_time() - c0
    res = check(p, sol.tour)
    if not res.feasible or sol.status not in ("feasible", "optimal"):
        raise SystemExit(f"{p.name}: {sol.status}: {res.errors} {sol.message}")
    greedy = solve(p, SolveParams(method="greedy")).cost
    st = sol.stats
    assert isinstance(st, HeuristicStats)
    row = Row(p.name, p.n_items, res.cost, greedy, float("nan"), sol.seconds, cpu, float("nan"), sol.bound,
              st.bound.seconds, st.bound.complete)
    return row, st


def generated(n: int, seed: int) -> Problem:
    """n items and n placeholders uniform in the unit square, start = end = (0, 0), like the study's sets."""
    rng = np.random.default_rng(np.random.SeedSequence([n, seed]))
    xy = rng.uniform(0.0, 1.0, (2 * n, 2))
    items = tuple(Item((float(x), float(y))) for x, y in xy[:n])
    places = tuple(Placeholder((float(x), float(y))) for x, y in xy[n:])
    return Problem(items, places, (0.0, 0.0), (0.0, 0.0), f"uniform_{n}_{seed}")


def summary_author(size: int, rows: list[Row], g_mean: float, exact_mean: float) -> str:
    """One table row; `g_mean` is the study's mean Gurobi time over the whole size (the issue's yardstick),
    `exact_mean` arrange's exact mean time for the size (nan when unknown)."""
    gaps = [r.gap_pct for r in rows]
    ts = [r.seconds for r in rows]
    cpu = statistics.fmean(r.cpu_seconds for r in rows)
    greedy = statistics.fmean(100.0 * (r.greedy / r.reference - 1.0) for r in rows)
    return (
        f"| {size} | {len(rows)} | {statistics.fmean(gaps):.4f} | {statistics.median(gaps):.4f} | {max(gaps):.4f} "
        f"| {sum(g > 0.1 for g in gaps)} | {statistics.fmean(ts):.3f} | {statistics.median(ts):.3f} | {max(ts):.3f} "
        f"| {cpu:.3f} | {g_mean:.3f} | {statistics.fmean(ts) / g_mean:.3f} | {cpu / g_mean:.3f} "
        f"| {_fmt(exact_mean, 3)} | {_fmt(statistics.fmean(ts) / exact_mean, 3)} | {greedy:.1f} |"
    )


def _fmt(x: float, digits: int) -> str:
    return "n/a" if math.isnan(x) else f"{x:.{digits}f}"


def summary_factor(size: int, factor: float, rounds: int, rows: list[tuple[float, float]], g_mean: float,
                   exact_mean: float) -> str:
    """One row of the fewer-rounds table: (gap %, seconds) per instance."""
    gaps = [g for g, _ in rows]
    t = statistics.fmean(s for _, s in rows)
    return (f"| {size} | {factor:g} | {rounds} | {len(rows)} | {statistics.fmean(gaps):.4f} | {max(gaps):.4f} "
            f"| {sum(g > 0.1 for g in gaps)} | {t:.3f} | {t / g_mean:.3f} | {_fmt(t / exact_mean, 3)} |")


def summary_bound(size: int, rows: list[Row]) -> str:
    """The LP bound's row: time, distance below the published optimum, certified gap of the heuristic tour."""
    below = [r.bound_below_pct for r in rows]
    cert = [r.certified_pct for r in rows]
    bt = [r.bound_seconds for r in rows]
    tot = [r.seconds + r.bound_seconds for r in rows]
    return (
        f"| {size} | {len(rows)} | {statistics.fmean(bt):.3f} | {max(bt):.3f} | {statistics.fmean(tot):.3f} "
        f"| {statistics.fmean(below):.4f} | {max(below):.4f} | {statistics.fmean(cert):.4f} | {max(cert):.4f} "
        f"| {sum(r.bound_complete for r in rows)} |"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[100, 200, 300], help="author sizes (100, 200, 300)")
    ap.add_argument("--limit", type=int, default=None, help="first k instances per size (default: all 100)")
    ap.add_argument("--generated", type=int, nargs="*", default=[], help="sizes of generated instances, e.g. 1000 2000")
    ap.add_argument("--generated-count", type=int, default=2, help="generated instances per size")
    ap.add_argument("--time-limit", type=float, default=None, help="wall-time cap per author instance (s)")
    ap.add_argument("--generated-time-limit", type=float, default=None,
                    help=f"time limit of the solve call per generated instance (default: the solver's, "
                         f"{HEURISTIC_TIME_LIMIT:g} s)")
    ap.add_argument("--factors", type=float, nargs="*", default=[],
                    help="also run the author sizes with the default round schedule scaled by these factors")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=OUT, help="markdown table to write ('-' for none)")
    args = ap.parse_args(argv)
    params = HeuristicParams()

    # compile the kernels once, outside the timings
    heuristic_tour(generated(20, 0), params=HeuristicParams(rounds=10))

    exact = exact_means()
    lines_author: list[str] = []
    lines_factor: list[str] = []
    lines_bound: list[str] = []
    per_instance: list[str] = []
    for size in args.sizes:
        ref = published(str(size))
        probs = load_author_all(author_csv(str(size)))
        exps = sorted(probs)[: args.limit]
        rows = []
        for e in exps:
            best, dt = ref[e]
            r = run_one(probs[e], f"n{size}#{e}", args.seed, args.time_limit, params, best, dt)
            rows.append(r)
            print(f"{r.name}: cost {r.cost:.6f} published {best:.6f} gap {r.gap_pct:+.4f}% "
                  f"time {r.seconds:.3f}s cpu {r.cpu_seconds:.3f}s (Gurobi {dt:.2f}s) bound {r.bound:.6f} "
                  f"({r.bound_below_pct:.4f}% below, {r.bound_seconds:.3f}s)", flush=True)
            if r.gap_pct < -1e-7:
                per_instance.append(f"- {r.name}: heuristic {r.cost:.9f} < published {best:.9f}")
        g_mean = statistics.fmean(dt for _, dt in ref.values())
        line = summary_author(size, rows, g_mean, exact.get(size, float("nan")))
        print(line, flush=True)
        lines_author.append(line)
        line = summary_bound(size, rows)
        print(line, flush=True)
        lines_bound.append(line)
        for f in args.factors:
            fp = replace(params, rounds_scale=params.rounds_scale * f, min_rounds=max(1, round(params.min_rounds * f)))
            frows = []
            for e in exps:
                best, _ = ref[e]
                tour, seconds = timed_tour(probs[e], args.seed, args.time_limit, fp)
                frows.append((100.0 * (check(probs[e], tour).cost / best - 1.0), seconds))
            line = summary_factor(size, f, fp.round_count(size), frows, g_mean, exact.get(size, float("nan")))
            print(line, flush=True)
            lines_factor.append(line)

    lines_gen: list[str] = []
    for n in args.generated:
        for k in range(args.generated_count):
            p = generated(n, k)
            r, st = run_generated(p, args.seed, args.generated_time_limit)
            line = (f"| {p.name} | {n} | {r.cost:.4f} | {r.bound:.4f} | {r.certified_pct:.3f} "
                    f"| {'yes' if r.bound_complete else 'no'} | {r.greedy:.4f} | {100 * (1 - r.cost / r.greedy):.1f} "
                    f"| {r.seconds:.1f} | {st.search.seconds:.1f} | {r.bound_seconds:.1f} "
                    f"| {r.cpu_seconds:.1f} | {st.search.rounds} |")
            print(line, flush=True)
            lines_gen.append(line)

    if str(args.out) != "-":
        doc = [
            "# Heuristic solver benchmark",
            "",
            f"Command: `{' '.join(['.venv/bin/python', 'benchmarks/heuristic.py', *(argv or sys.argv[1:])])}`",
            "",
            f"Machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
            f"compiled kernels: {'yes' if kernels_compiled() else 'no (plain Python)'}; one thread; seed {args.seed}; "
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
                "the heuristic's CPU time (less sensitive to other load on the machine). Exact mean s = arrange's",
                "own exact solver (`method=\"mip\"`, proven optimal) on this machine, read from the `## Size N`",
                "sections of benchmarks/author_study.md; exact ratio = heuristic mean wall time / that mean.",
                "",
                "| pairs | instances | mean gap % | median gap % | max gap % | >0.1% | mean s | median s | max s "
                "| mean CPU s | Gurobi mean s | time ratio | CPU ratio | exact mean s | exact ratio | greedy gap % |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
                *lines_author,
                "",
                "LP bound with subtour cuts for each heuristic tour (`arrange.solver.lp_bound`, run to the end):",
                "below % = 1 - bound / published optimum; certified % = (heuristic cost - bound) / cost, the gap",
                "the answer proves by itself; total s = heuristic + bound, what `solve(method=\"heuristic\")` costs;",
                "complete = LP solved to the end (no violated cut found, no link of negative reduced cost).",
                "",
                "| pairs | instances | bound mean s | bound max s | total mean s | below % mean | below % max "
                "| certified % mean | certified % max | complete |",
                "|---|---|---|---|---|---|---|---|---|---|",
                *lines_bound,
                "",
            ]
            if lines_factor:
                doc += [
                    "Fewer rounds: the heuristic tour alone (no bound) with the default round schedule scaled by",
                    "`factor` (rounds = ILS rounds at that size), all else default; time and exact ratio as above.",
                    "",
                    "| pairs | factor | rounds | instances | mean gap % | max gap % | >0.1% | mean s | time ratio "
                    "| exact ratio |",
                    "|---|---|---|---|---|---|---|---|---|---|",
                    *lines_factor,
                    "",
                ]
            if per_instance:
                doc += ["Tours cheaper than published:", "", *per_instance, ""]
        if lines_gen:
            doc += [
                "## Generated instances (uniform in the unit square, start = end = (0, 0))",
                "",
                "The whole call `solve(problem, SolveParams(method=\"heuristic\", time_limit="
                f"{args.generated_time_limit}))` per instance (None: the default budget of {HEURISTIC_TIME_LIMIT:g} s "
                "for tour + bound; the local search may use 60 % of it, the bound the rest). gap % = (cost - bound)",
                "/ cost with the LP bound with subtour cuts; complete = the LP was solved to the end before the",
                "time limit. seconds = the whole call (wall); heuristic s / bound s = its split; rounds = ILS rounds",
                "done.",
                "",
                "| instance | pairs | cost | LP bound | gap % | complete | greedy | better than greedy % | seconds "
                "| heuristic s | bound s | CPU s | rounds |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
                *lines_gen,
                "",
            ]
        doc.append(f"Written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.")
        write_text_atomic(args.out, "\n".join(doc) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
