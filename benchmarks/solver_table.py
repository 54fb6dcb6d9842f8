"""Reproduce the paper's time-frame table on this machine, all methods side by side, plus the typed sets.

Per time-frame instance: MIP time, shaking time (exhaustive, as the paper describes, and with
lower-bound pruning), distances of MIP, shaking and greedy, greedy's error and the number of orders;
then mean and standard deviation. For the typed sets (chess, packing, conveyor, tiny): proven count,
agreement with the reference optimum and MIP time. Writes benchmarks/solver_table.md.

    python benchmarks/solver_table.py            # everything (a few minutes: exhaustive shaking dominates)
    python benchmarks/solver_table.py --quick    # every 5th time-frame instance, no exhaustive shaking
"""

from __future__ import annotations

import argparse
import glob
import os
import platform
import statistics as st
import sys
import time
from importlib.metadata import version
from pathlib import Path

from arrange import datasets
from arrange.problem import Problem, load
from arrange.solver import ShakingParams, Solution, SolveParams, solve

HERE = Path(__file__).resolve().parent
DATA = datasets.root()
PAPER_MIP_MEAN_S = 2.96  # the paper's time-frame table: Gurobi MIP mean on 22 cores
PAPER_SHAKING_RATIO = 11.6  # the paper: shaking mean time / MIP mean time


def timed(problem: Problem, **kw: object) -> Solution:
    return solve(problem, SolveParams(**kw))  # type: ignore[arg-type]


def fmt(x: float, nd: int = 3) -> str:
    return f"{x:.{nd}f}"


def time_frame_table(files: list[Path], exhaustive: bool) -> tuple[list[str], dict[str, float]]:
    rows = ["| instance | orders | MIP s | shaking s | pruned shaking s | MIP dist | shaking dist | greedy dist "
            "| greedy error % | all optimal |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|:---:|"]
    cols: dict[str, list[float]] = {k: [] for k in ("mip_s", "shk_s", "prn_s", "mip", "shk", "grd", "err", "orders")}
    bad = 0
    for f in files:
        p = load(f)
        ref = p.extras["reference"]["optimal_cost"]
        mip = timed(p, method="mip")
        shk = timed(p, method="shaking") if exhaustive else None
        prn = timed(p, method="shaking", shaking=ShakingParams(prune=True))
        grd = timed(p, method="greedy")
        exact = [mip, prn] + ([shk] if shk else [])
        ok = all(abs(s.cost - ref) <= 1e-6 * ref for s in exact) and mip.status == "optimal"
        bad += not ok
        orders = p.extras["reference"]["orderings"]
        err = 100 * (grd.cost - mip.cost) / mip.cost
        cols["mip_s"].append(mip.seconds)
        cols["prn_s"].append(prn.seconds)
        if shk:
            cols["shk_s"].append(shk.seconds)
        cols["mip"].append(mip.cost)
        cols["shk"].append(prn.cost)
        cols["grd"].append(grd.cost)
        cols["err"].append(err)
        cols["orders"].append(float(orders))
        rows.append(f"| {p.name} | {orders:,} | {fmt(mip.seconds)} | {fmt(shk.seconds) if shk else '-'} | "
                    f"{fmt(prn.seconds)} | {fmt(mip.cost, 4)} | {fmt(prn.cost, 4)} | {fmt(grd.cost, 4)} | "
                    f"{fmt(err, 2)} | {'yes' if ok else 'NO'} |")
        print(rows[-1], flush=True)
    for label, fn in (("mean", st.mean), ("std", st.stdev)):
        def c(k: str, nd: int = 3, fn=fn) -> str:
            return fmt(fn(cols[k]), nd) if len(cols[k]) > 1 else "-"
        rows.append(f"| **{label}** | {c('orders', 0)} | {c('mip_s')} | {c('shk_s')} | {c('prn_s')} | "
                    f"{c('mip', 4)} | {c('shk', 4)} | {c('grd', 4)} | {c('err', 2)} | |")
    summary = {"mip_mean": st.mean(cols["mip_s"]), "prn_mean": st.mean(cols["prn_s"]),
               "shk_mean": st.mean(cols["shk_s"]) if cols["shk_s"] else float("nan"),
               "mip_median": st.median(cols["mip_s"]), "bad": float(bad), "n": float(len(files)),
               "greedy_err": st.mean(cols["err"])}
    return rows, summary


def typed_table() -> list[str]:
    rows = ["| set | instances | proven optimal | equal to reference | MIP mean s | MIP median s | MIP max s "
            "| greedy above optimal, mean % |",
            "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for name in ("chess", "packing", "conveyor", "tiny"):
        files = sorted(glob.glob(str(DATA / "typed" / name / "*.json")))
        ts, errs = [], []
        proven = equal = 0
        for f in files:
            p = load(f)
            ref = p.extras["reference"]["optimal_cost"]
            s = timed(p, method="mip")
            g = timed(p, method="greedy")
            ts.append(s.seconds)
            errs.append(100 * (g.cost - s.cost) / s.cost)
            proven += s.status == "optimal" and s.gap == 0.0
            equal += abs(s.cost - ref) <= 1e-6 * ref
        rows.append(f"| {name} | {len(files)} | {proven} | {equal} | {fmt(st.mean(ts))} | {fmt(st.median(ts))} | "
                    f"{fmt(max(ts))} | {fmt(st.mean(errs), 2)} |")
        print(rows[-1], flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="every 5th time-frame instance, no exhaustive shaking")
    ap.add_argument("--no-exhaustive", action="store_true", help="skip the exhaustive shaking run")
    ap.add_argument("--out", type=Path, default=HERE / "solver_table.md")
    args = ap.parse_args(argv)
    files = [Path(f) for f in sorted(glob.glob(str(DATA / "timeframe46" / "*.json")))]
    if not files:
        print(f"no time-frame instances under {DATA}", file=sys.stderr)
        return 2
    exhaustive = not (args.quick or args.no_exhaustive)
    if args.quick:
        files = files[::5]
    solve(load(files[0]))  # load the solver libraries before timing
    t0 = time.perf_counter()
    tf_rows, s = time_frame_table(files, exhaustive)
    ty_rows = typed_table()
    wall = time.perf_counter() - t0
    ratio = s["shk_mean"] / s["mip_mean"] if exhaustive else float("nan")
    lines = [
        "# Solver table: time-frame set (the paper's table) and typed sets",
        "",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, highspy {version('highspy')}; one thread per solve; all methods in one "
        f"run (`python benchmarks/solver_table.py{' --quick' if args.quick else ''}`), {wall:.0f} s in all.",
        "",
        "## Headline",
        "",
        f"- Time-frame set ({int(s['n'])} instances): every MIP and shaking answer equals the reference optimum: "
        f"{'yes' if s['bad'] == 0 else 'NO (' + str(int(s['bad'])) + ' differ)'}.",
        f"- MIP mean {s['mip_mean']:.3f} s (median {s['mip_median']:.3f} s); the paper: {PAPER_MIP_MEAN_S} s "
        f"with Gurobi on 22 cores.",
        (f"- Exhaustive shaking mean {s['shk_mean']:.2f} s = {ratio:.1f}x the MIP (the paper: "
         f"{PAPER_SHAKING_RATIO}x)." if exhaustive else "- Exhaustive shaking not run (--quick/--no-exhaustive)."),
        f"- Shaking with lower-bound pruning mean {s['prn_mean']:.2f} s "
        f"({s['prn_mean'] / s['mip_mean']:.1f}x the MIP).",
        f"- Greedy is {s['greedy_err']:.2f} % above the optimum on average.",
        "",
        "## Time-frame instances",
        "",
        *tf_rows,
        "",
        "## Typed sets",
        "",
        *ty_rows,
        "",
    ]
    args.out.write_text("\n".join(lines))
    print(f"wrote {args.out}")
    return 0 if s["bad"] == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
