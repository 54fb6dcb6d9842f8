"""Benchmark of the exact solver on the earlier study's single-type instances against its published Gurobi runs.

One size per command (`--size 32ic|32xq|100|200|300`, `--limit K` for the first K instances). Every instance
is solved with `arrange.solver.solve` (method mip, gaps 0); the benchmark checks that each answer is proven
optimal with the bound equal to the cost and never above the published cost (which was solved to Gurobi's
default 1e-4 relative gap), prints the mean, median and max time and their ratio to the published times,
lists the instances where arrange's tour is cheaper than the published one, and writes the size's section
of benchmarks/author_study.md (other sizes' sections are kept).

    .venv/bin/python benchmarks/author_study.py --size 100 --limit 20
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import re
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from arrange.problem import load_author_all, write_text_atomic
from arrange.solver import SolveParams, check, solve

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "author_jra"
OUT = ROOT / "benchmarks" / "author_study.md"
SIZES = {"32ic": ("32_ic", "32_ic"), "32xq": ("32_xq", "32_xq"), "100": ("100", "100"),
         "200": ("200", "200"), "300": ("300", "300")}
COST_TOL = 1e-9  # relative: "not above the published cost" allows float noise only


@dataclass(frozen=True)
class Row:
    """One instance's outcome beside the published run."""

    experiment: int
    status: str
    cost: float
    bound: float
    seconds: float
    published_cost: float
    published_seconds: float
    nodes: float

    @property
    def proven(self) -> bool:
        return self.status == "optimal" and self.bound == self.cost

    @property
    def not_worse(self) -> bool:
        return self.cost <= self.published_cost * (1.0 + COST_TOL)


def published(tag: str) -> dict[int, tuple[float, float]]:
    """experiment_id -> (best_cost, seconds) of the study's Gurobi runs."""
    path = DATA / "gurobi_results" / f"updated_experiment_n_{tag}_results.csv"
    with path.open(newline="") as f:
        return {int(r["experiment_id"]): (float(r["best_cost"]), float(r["dt"])) for r in csv.DictReader(f)}


def run(size: str, limit: int | None, time_limit: float | None) -> list[Row]:
    """Solve the first `limit` instances of one size and print one line per instance."""
    data_tag, res_tag = SIZES[size]
    probs = load_author_all(DATA / f"experimental_n_{data_tag}_data.csv")
    pub = published(res_tag)
    keys = sorted(probs)[:limit] if limit else sorted(probs)
    # one tiny solve first, so that one-time compilation is not charged to the first instance
    solve(probs[keys[0]], SolveParams(method="greedy"))
    from arrange.solver.heuristic import heuristic_tour

    heuristic_tour(probs[keys[0]])
    rows = []
    for k in keys:
        p = probs[k]
        sol = solve(p, SolveParams(method="mip", time_limit=time_limit))
        verdict = check(p, sol.tour)
        if not verdict.feasible:
            raise SystemExit(f"experiment {k}: infeasible tour: {verdict.errors}")
        pc, pt = pub[k - 1000]
        row = Row(k, sol.status, verdict.cost, sol.bound, sol.seconds, pc, pt,
                  sol.stats.get("bb_nodes", sol.stats.get("mip_nodes", 0.0)))
        rows.append(row)
        print(f"{k}  {row.status:8s} cost {row.cost:.9f}  published {pc:.9f}  diff {row.cost - pc:+.2e}  "
              f"{row.seconds:7.3f} s (published {pt:7.3f} s)  nodes {row.nodes:.0f}", flush=True)
    return rows


def summary(size: str, rows: list[Row]) -> list[str]:
    """Markdown lines of one size's results."""
    t = [r.seconds for r in rows]
    g = [r.published_seconds for r in rows]
    proven = sum(r.proven for r in rows)
    worse = [r for r in rows if not r.not_worse]
    cheaper = [r for r in rows if r.cost < r.published_cost * (1.0 - COST_TOL)]
    lines = [
        f"## Size {size}",
        "",
        f"{len(rows)} instances, {proven} proven optimal (status optimal, bound = cost), "
        f"{len(worse)} above the published cost.",
        "",
        "| | arrange (s) | published Gurobi (s) | ratio |",
        "|---|---:|---:|---:|",
        f"| mean | {statistics.mean(t):.3f} | {statistics.mean(g):.3f} | "
        f"{statistics.mean(t) / statistics.mean(g):.2f} |",
        f"| median | {statistics.median(t):.3f} | {statistics.median(g):.3f} | "
        f"{statistics.median(t) / statistics.median(g):.2f} |",
        f"| max | {max(t):.3f} | {max(g):.3f} | {max(t) / max(g):.2f} |",
        "",
    ]
    if cheaper:
        lines += ["Instances where arrange's proven optimum is cheaper than the published cost:", "",
                  "| experiment | arrange | published | difference |", "|---|---:|---:|---:|"]
        lines += [f"| {r.experiment} | {r.cost:.9f} | {r.published_cost:.9f} | {r.cost - r.published_cost:+.2e} |"
                  for r in cheaper]
    else:
        lines.append("No instance where arrange's tour is cheaper than the published one by more than float noise.")
    if worse:
        lines += ["", "Instances above the published cost: " + ", ".join(str(r.experiment) for r in worse)]
    lines.append("")
    return lines


def write(size: str, rows: list[Row], limit: int | None, time_limit: float | None) -> None:
    """Replace this size's section of the results file, keep the others."""
    head = [
        "# The earlier study's instances: arrange's exact solver against the published Gurobi runs",
        "",
        "Written by `benchmarks/author_study.py` (one size per run). arrange: `solve(problem, "
        "SolveParams(method='mip'))`, gaps 0, one thread; published: Gurobi 12 on a 22-core laptop "
        "(`gurobi_results/*.csv`, solved to the default 1e-4 relative gap).",
        "",
    ]
    sections: dict[str, str] = {}
    if OUT.exists():
        text = OUT.read_text()
        for m in re.finditer(r"^## Size (\S+)\n(.*?)(?=^## Size |\Z)", text, flags=re.S | re.M):
            sections[m.group(1)] = m.group(0).rstrip() + "\n"
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {sys.version.split()[0]}"
    body = summary(size, rows)
    body.insert(2, f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {machine}"
                   + (f", first {limit} instances" if limit else "")
                   + (f", time limit {time_limit:g} s per instance" if time_limit else "") + ".")
    body.insert(3, "")
    sections[size] = "\n".join(body).rstrip() + "\n"
    order = [s for s in SIZES if s in sections]
    write_text_atomic(OUT, "\n".join(head) + "\n" + "\n".join(sections[s] for s in order))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", required=True, choices=sorted(SIZES))
    ap.add_argument("--limit", type=int, default=None, help="only the first K instances")
    ap.add_argument("--time-limit", type=float, default=None, help="per-instance time limit (s)")
    ap.add_argument("--no-write", action="store_true", help="print only, leave author_study.md alone")
    a = ap.parse_args(argv)
    if a.limit is not None and a.limit < 1:
        ap.error(f"--limit: expected at least 1, got {a.limit}")
    rows = run(a.size, a.limit, a.time_limit)
    print("\n".join(summary(a.size, rows)))
    if not a.no_write:
        write(a.size, rows, a.limit, a.time_limit)
    ok = all(r.proven and r.not_worse for r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
