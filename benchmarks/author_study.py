"""Benchmark of the exact solver on the earlier study's single-type instances against its published Gurobi runs.

One size per command (`--size 32ic|32xq|100|200|300`, `--limit K` for the first K instances). Every instance
is solved with `arrange.solver.solve` (method mip, gaps 0); the benchmark checks that each answer is proven
optimal with the bound equal to the cost and never above the published cost (which was solved to Gurobi's
default 1e-4 relative gap), prints the mean, median and max time and their ratio to the published times,
lists the instances where arrange's tour is cheaper than the published one, and writes the size's section
of benchmarks/author_study.md (other sizes' sections are kept).

On the 32-pair sets the study's reference model (benchmarks/gurobi_reference.py) is also solved with Gurobi
on this machine, instance by instance right after arrange (one thread, MIPGap 0 for both), and the table gets
the ratio arrange / Gurobi here and a check that both optima agree. That needs `gurobipy` (benchmark-only:
`pip install -e .[bench]`; its size-limited licence fits the 32-pair models only); without it, or with
`--no-gurobi`, the column is skipped.

    .venv/bin/python benchmarks/author_study.py --size 100 --limit 20
    .venv/bin/python benchmarks/author_study.py --size 32ic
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
from dataclasses import dataclass
from pathlib import Path

from arrange.datasets import author_csv, published
from arrange.problem import load_author_all, write_text_atomic
from arrange.solver import ArcStats, LinkStats, Solution, SolveParams, check, heuristic_tour, solve

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "author_study.md"
SIZES = {"32ic": ("32_ic", "32_ic"), "32xq": ("32_xq", "32_xq"), "100": ("100", "100"),
         "200": ("200", "200"), "300": ("300", "300")}
COST_TOL = 1e-9  # relative: "not above the published cost" allows float noise only
AGREE_TOL = 1e-6  # relative: arrange's and Gurobi's proven optima count as equal within this
GUROBI_SIZES = ("32ic", "32xq")  # the size-limited licence (2,000 variables) fits these models only
INSTALL_HINT = "install it with `pip install -e .[bench]`"


@dataclass(frozen=True)
class Side:
    """Gurobi's outcome on the reference model for one instance; status "refused" when the licence said no."""

    status: str
    cost: float
    bound: float
    seconds: float
    runtime: float
    nodes: float
    message: str = ""

    @property
    def solved(self) -> bool:
        return self.status == "optimal" and math.isfinite(self.cost)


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
    gurobi: Side | None = None

    @property
    def proven(self) -> bool:
        return self.status == "optimal" and self.bound == self.cost

    @property
    def not_worse(self) -> bool:
        return self.cost <= self.published_cost * (1.0 + COST_TOL)

    @property
    def disagrees(self) -> bool:
        """Both proven optimal, yet the optima differ by more than AGREE_TOL relative."""
        g = self.gurobi
        return g is not None and g.solved and self.proven and abs(self.cost - g.cost) > AGREE_TOL * abs(g.cost)


class Reference:
    """The Gurobi side of the benchmark: the reference solver and one started environment for the whole run."""

    def __init__(self, time_limit: float | None) -> None:
        if str(Path(__file__).resolve().parent) not in sys.path:
            sys.path.insert(0, str(Path(__file__).resolve().parent))
        import gurobi_reference
        import gurobipy

        self.mod = gurobi_reference
        self.version = ".".join(str(v) for v in gurobipy.gurobi.version())
        self.env = gurobi_reference.quiet_env()
        self.time_limit = time_limit

    def solve(self, problem) -> Side:
        """Solve one instance with Threads=1 and MIPGap=0; a licence refusal becomes a "refused" Side."""
        try:
            r = self.mod.solve_reference(problem, threads=1, time_limit=self.time_limit, mip_gap=0.0, env=self.env)
        except self.mod.ReferenceRefused as err:
            return Side("refused", math.inf, -math.inf, math.nan, math.nan, 0.0, str(err))
        return Side(r.status, r.cost, r.bound, r.seconds, r.runtime, r.nodes, r.message)


def reference_or_none(size: str, no_gurobi: bool, time_limit: float | None) -> Reference | None:
    """The Gurobi side when this size has it and gurobipy is importable; otherwise say why it is skipped."""
    if size not in GUROBI_SIZES or no_gurobi:
        if size in GUROBI_SIZES:
            print("Side-by-side Gurobi column skipped (--no-gurobi).")
        return None
    try:
        import gurobipy  # noqa: F401
    except ImportError:
        print(f"gurobipy is not installed: the side-by-side Gurobi column is skipped; {INSTALL_HINT}.")
        return None
    return Reference(time_limit)


def branch_nodes(sol: Solution) -> int:
    """Nodes of the exact method's branch and cut (0 when the root settled it)."""
    st = sol.stats
    return st.branch.nodes if isinstance(st, LinkStats | ArcStats) and st.branch is not None else 0


def run(size: str, limit: int | None, time_limit: float | None, ref: Reference | None = None) -> list[Row]:
    """Solve the first `limit` instances of one size and print one line per instance.

    With `ref`, each instance is solved by Gurobi right after arrange, so that machine load hits both alike.
    """
    data_tag, res_tag = SIZES[size]
    probs = load_author_all(author_csv(data_tag))
    pub = published(res_tag)
    keys = sorted(probs)[:limit] if limit else sorted(probs)
    # one tiny solve first, so that one-time compilation is not charged to the first instance
    solve(probs[keys[0]], SolveParams(method="greedy"))
    heuristic_tour(probs[keys[0]])
    if ref is not None:
        ref.solve(probs[keys[0]])  # likewise Gurobi's first model
    rows = []
    for k in keys:
        p = probs[k]
        sol = solve(p, SolveParams(method="mip", time_limit=time_limit))
        verdict = check(p, sol.tour)
        if not verdict.feasible:
            raise SystemExit(f"experiment {k}: infeasible tour: {verdict.errors}")
        side = ref.solve(p) if ref is not None else None
        pc, pt = pub[k]
        row = Row(k, sol.status, verdict.cost, sol.bound, sol.seconds, pc, pt,
                  branch_nodes(sol), side)
        rows.append(row)
        line = (f"{k}  {row.status:8s} cost {row.cost:.9f}  published {pc:.9f}  diff {row.cost - pc:+.2e}  "
                f"{row.seconds:7.3f} s (published {pt:7.3f} s)  nodes {row.nodes:.0f}")
        if side is not None and side.status == "refused":
            line += f"  | Gurobi here: REFUSED by the licence: {side.message}"
        elif side is not None:
            line += (f"  | Gurobi here {side.status} {side.cost:.9f} ({side.cost - row.cost:+.1e}) "
                     f"{side.seconds:7.3f} s nodes {side.nodes:.0f}" + ("  DISAGREE" if row.disagrees else ""))
        print(line, flush=True)
    return rows


def gurobi_summary(rows: list[Row], version: str) -> list[str]:
    """Markdown lines of the side-by-side comparison with Gurobi on this machine."""
    refused = [r for r in rows if r.gurobi is not None and r.gurobi.status == "refused"]
    ran = [r for r in rows if r.gurobi is not None and r.gurobi.status != "refused"]
    lines = [f"Side by side on this machine: the study's reference model (links, degree rows, subtour cuts added "
             f"lazily on incumbents) with Gurobi {version} (gurobipy, size-limited licence), Threads=1, MIPGap=0, "
             f"otherwise defaults, solved right after arrange on each instance. Gurobi's time is model building "
             f"plus optimize; arrange's is the whole `solve` call (heuristic start included).", ""]
    if refused:
        lines += ["Instances the Gurobi licence refused (model too large): "
                  + ", ".join(str(r.experiment) for r in refused), ""]
    if not ran:
        return lines + ["No instance solved by Gurobi here.", ""]
    a = [r.seconds for r in ran]
    g = [r.gurobi.seconds for r in ran if r.gurobi is not None]
    rt = [r.gurobi.runtime for r in ran if r.gurobi is not None]
    p = [r.published_seconds for r in ran]
    solved = sum(r.gurobi.solved for r in ran if r.gurobi is not None)
    agree = sum(r.proven and r.gurobi is not None and r.gurobi.solved and not r.disagrees for r in ran)
    lines += [
        f"{len(ran)} instances solved by both" + (f" (of {len(rows)})" if refused else "")
        + f"; Gurobi proved {solved} optimal; both optima agree within {AGREE_TOL:g} relative on {agree}.",
        "",
        "| | arrange (s) | Gurobi here (s) | Gurobi here, optimize only (s) | published Gurobi (s) "
        "| arrange / Gurobi here |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, f in (("mean", statistics.mean), ("median", statistics.median), ("max", max)):
        lines.append(f"| {name} | {f(a):.3f} | {f(g):.3f} | {f(rt):.3f} | {f(p):.3f} | {f(a) / f(g):.2f} |")
    lines.append("")
    bad = [r for r in ran if r.disagrees]
    if bad:
        lines += ["Instances where the two proven optima differ by more than the tolerance:", "",
                  "| experiment | arrange | Gurobi here | difference |", "|---|---:|---:|---:|"]
        lines += [f"| {r.experiment} | {r.cost:.9f} | {r.gurobi.cost:.9f} | {r.cost - r.gurobi.cost:+.2e} |"
                  for r in bad if r.gurobi is not None]
        lines.append("")
    unsolved = [r for r in ran if r.gurobi is not None and not r.gurobi.solved]
    if unsolved:
        lines += ["Instances Gurobi did not prove optimal here: " + ", ".join(
            f"{r.experiment} ({r.gurobi.status}{': ' + r.gurobi.message if r.gurobi.message else ''})"
            for r in unsolved if r.gurobi is not None), ""]
    return lines


def summary(size: str, rows: list[Row], gurobi_version: str | None = None) -> list[str]:
    """Markdown lines of one size's results; with `gurobi_version`, also the side-by-side comparison."""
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
    if gurobi_version is not None:
        lines += gurobi_summary(rows, gurobi_version)
    return lines


def write(size: str, rows: list[Row], limit: int | None, time_limit: float | None,
          gurobi_version: str | None = None) -> None:
    """Replace this size's section of the results file, keep the others."""
    head = [
        "# The earlier study's instances: arrange's exact solver against the published Gurobi runs",
        "",
        "Written by `benchmarks/author_study.py` (one size per run). arrange: `solve(problem, "
        "SolveParams(method='mip'))`, gaps 0, one thread; published: Gurobi 12 on a 22-core laptop "
        "(`gurobi_results/*.csv`, solved to the default 1e-4 relative gap). On the 32-pair sets the study's "
        "reference model is also run with Gurobi on this machine (`benchmarks/gurobi_reference.py`; needs the "
        "benchmark-only extra, `pip install -e .[bench]`).",
        "",
    ]
    sections: dict[str, str] = {}
    if OUT.exists():
        text = OUT.read_text()
        for m in re.finditer(r"^## Size (\S+)\n(.*?)(?=^## Size |\Z)", text, flags=re.S | re.M):
            sections[m.group(1)] = m.group(0).rstrip() + "\n"
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {sys.version.split()[0]}"
    body = summary(size, rows, gurobi_version)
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
    ap.add_argument("--no-gurobi", action="store_true",
                    help="skip the side-by-side Gurobi column on the 32-pair sets")
    a = ap.parse_args(argv)
    if a.limit is not None and a.limit < 1:
        ap.error(f"--limit: expected at least 1, got {a.limit}")
    if a.time_limit is not None and not (a.time_limit > 0 and math.isfinite(a.time_limit)):
        ap.error(f"--time-limit: expected a positive number of seconds, got {a.time_limit}")
    ref = reference_or_none(a.size, a.no_gurobi, a.time_limit)
    version = ref.version if ref is not None else None
    rows = run(a.size, a.limit, a.time_limit, ref)
    print("\n".join(summary(a.size, rows, version)))
    if not a.no_write:
        write(a.size, rows, a.limit, a.time_limit, version)
    ok = all(r.proven and r.not_worse and not r.disagrees for r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
