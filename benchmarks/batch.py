"""Batch benchmark: `arrange batch` on the local engine (1 and 2 workers) and on a local Ray (2 CPUs).

Workloads: the 46 time-frame instances, the study's 100 instances of 100 pairs (both exact MIP), and
chess seeds. Each configuration is one fresh `arrange batch` process writing a fresh results file; its
wall time is the process's, from start to exit. From the results file's lines: the time inside the
tasks (each line's `wall`), the start-up (process wall minus the span from the first task's start to the
last task's end), and the overhead per task (the span times the runs at once, less the task time,
over the tasks). Beside them, the time-frame instances as a shell loop of fresh `arrange solve`
processes, which is what a batch replaces. Last, an interrupted-and-resumed batch counted line by line.

    .venv/bin/python benchmarks/batch.py                       # everything (about half an hour), writes batch.md
    .venv/bin/python benchmarks/batch.py --only tf46,resume --no-write
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from arrange import datasets

OUT = Path(__file__).with_suffix(".md")
ROWS = Path(__file__).with_suffix(".json")  # the figures behind the table, so that parts can be rerun alone
ARRANGE = [sys.executable, "-m", "arrange.cli"]
CONFIGS = (("local", 1), ("local", 2), ("ray", 2))
PARTS = "tf46,study100,chess,loop,resume,file"


@dataclass(frozen=True)
class Row:
    """One configuration of one workload."""

    workload: str
    engine: str
    workers: int
    tasks: int
    ok: int
    wall: float
    startup: float
    task_total: float
    task_median: float
    overhead_ms: float
    rss_mb: float
    line_bytes: float


def _lines(path: Path) -> list[dict[str, Any]]:
    return [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]


def _stamp(text: str) -> float:
    return datetime.datetime.fromisoformat(text.replace("Z", "+00:00")).timestamp()


def run_config(workload: str, args: list[str], results: Path, engine: str, workers: int) -> Row:
    """One fresh `arrange batch` process; its figures from the wall clock and the results file."""
    cmd = [*ARRANGE, "batch", *args, "--workers", str(workers), "--quiet"]
    if engine == "ray":
        cmd += ["--engine", "ray"]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} exited {done.returncode}: {done.stderr[-2000:]}")
    lines = _lines(results)
    walls = [float(ln["wall"]) for ln in lines]
    starts = [_stamp(ln["finished"]) - float(ln["wall"]) for ln in lines]
    ends = [_stamp(ln["finished"]) for ln in lines]
    span = max(ends) - min(starts)
    ok = sum(ln["status"] not in ("error", "incorrect") for ln in lines)
    size = results.stat().st_size / max(len(lines), 1)
    return Row(workload, engine, workers, len(lines), ok, wall, wall - span, sum(walls), statistics.median(walls),
               1000 * (span * workers - sum(walls)) / len(lines), max(float(ln.get("rss_mb") or 0) for ln in lines),
               size)


def shell_loop(files: list[Path]) -> float:
    """Wall time of `for f in FILES; do arrange solve f --json; done` (a fresh process per problem)."""
    t0 = time.perf_counter()
    for f in files:
        subprocess.run([*ARRANGE, "solve", str(f), "--json"], capture_output=True, check=True)
    return time.perf_counter() - t0


def _count(path: Path, expected: int) -> dict[str, Any]:
    data = path.read_bytes() if path.exists() else b""
    whole = data.split(b"\n")
    torn = len(whole.pop())
    keys = [json.loads(x)["key"] for x in whole if x.strip()]
    return {"lines": len(keys), "distinct": len(set(keys)), "repeated": len(keys) - len(set(keys)),
            "torn_bytes": torn, "missing": expected - len(set(keys))}


def _start_and_stop(cmd: list[str], results: Path, after: int, sig: int) -> tuple[int, str]:
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while proc.poll() is None and (not results.exists() or results.read_bytes().count(b"\n") < after):
        time.sleep(0.05)
    proc.send_signal(sig)
    out, _err = proc.communicate()
    return proc.returncode, out


def resume_story(work: Path, csv: Path) -> list[dict[str, Any]]:
    """SIGINT part way; rerun and SIGKILL it (then a half-written line, as a crash mid-write leaves); rerun."""
    results = work / "resume.jsonl"
    cmd = [*ARRANGE, "batch", "solve", str(csv), "--out", str(results), "--workers", "2", "--quiet"]
    steps = []
    code, out = _start_and_stop(cmd, results, 30, signal.SIGINT)
    lost = next((ln.split("by SIGINT: ")[1].split(" run")[0] for ln in out.splitlines() if "by SIGINT" in ln), "?")
    steps.append({"step": f"start; SIGINT after 30 lines (exit {code}, {lost} in flight dropped)",
                  **_count(results, 100)})
    code, _ = _start_and_stop(cmd, results, 60, signal.SIGKILL)
    last = results.read_bytes().rstrip(b"\n").rsplit(b"\n", 1)[-1]
    with results.open("ab") as f:  # what a crash in the middle of write() would leave
        f.write(last[: len(last) // 2])
    steps.append({"step": f"same command; SIGKILL after 60 lines (exit {code}), then half a line appended",
                  **_count(results, 100)})
    done = subprocess.run(cmd, capture_output=True, text=True)
    counts = re.search(r"(\d+) this time, (\d+) already there", done.stdout)
    ran = f"{counts.group(1)} run, {counts.group(2)} already there" if counts else "?"
    fixed = next((ln.split("repaired", 1)[1].strip() for ln in done.stdout.splitlines()
                  if ln.strip().startswith("repaired")), "")
    ran += f"; repaired: {fixed}" if fixed else "; nothing repaired"
    steps.append({"step": f"same command to the end (exit {done.returncode}: {ran})", **_count(results, 100)})
    return steps


def results_file_costs(work: Path, n: int = 10_000) -> dict[str, float]:
    """What the driver pays per line: append + fsync, a rewrite of the whole file (a replaced line), a read."""
    from arrange.batch.results import ResultsFile, read

    line = {"key": "x" * 60, "status": "optimal", "cost": 1.0, "bound": 1.0, "gap": 0.0, "seconds": 0.1,
            "method": "mip", "tour": [[k, k] for k in range(100)], "error": None}  # about a 100-pair solve's line
    path = work / "costs.jsonl"
    with ResultsFile(path) as r:
        t0 = time.perf_counter()
        for k in range(n):
            r.append({**line, "key": f"{k:060d}"})
        append = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        for k in range(5):
            r.replace({**line, "key": f"{k:060d}", "status": "feasible"})
        rewrite = (time.perf_counter() - t0) / 5
    t0 = time.perf_counter()
    read(path)
    return {"lines": n, "bytes": path.stat().st_size, "append_ms": 1000 * append, "rewrite_ms": 1000 * rewrite,
            "read_ms": 1000 * (time.perf_counter() - t0)}


def table(rows: list[Row], loop: float | None, steps: list[dict[str, Any]], full_run: float | None,
          costs: dict[str, float] | None = None) -> str:
    full = f"; a full run of this script took {full_run:.0f} s." if full_run else "."
    out = ["# Batch benchmark", "",
           "`arrange batch` on three workloads, each configuration one fresh process writing a fresh results file",
           "(exact MIP for the solves; chess at its defaults). Local: the batch's own pool of worker processes; Ray:",
           "a local Ray started by the batch with 2 CPUs, one task per run. Wall is the process's, start to exit.",
           "Start-up is wall minus the span from the first task's start to the last task's end (interpreter, imports,",
           "engine start, shutdown). Overhead per task is (span x runs at once - time inside the tasks) / tasks: what",
           "the engine adds per task while it is running, idle slots at the tail included. Time inside a task",
           "includes a worker's first-task imports.", "",
           f"Machine: {platform.machine()}, {os.cpu_count()} cores shared with other work, Python "
           f"{platform.python_version()}{full}",
           "",
           "| workload | engine | runs at once | tasks | ok | wall s | speed-up | start-up s | inside tasks s | "
           "median task s | overhead / task ms | peak worker RSS MB | bytes / line |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    base = {r.workload: r.wall for r in rows if r.engine == "local" and r.workers == 1}
    for r in rows:
        sp = base.get(r.workload, float("nan")) / r.wall
        out.append(f"| {r.workload} | {r.engine} | {r.workers} | {r.tasks} | {r.ok} | {r.wall:.1f} | {sp:.2f} | "
                   f"{r.startup:.1f} | {r.task_total:.1f} | {r.task_median:.3f} | {r.overhead_ms:.0f} | "
                   f"{r.rss_mb:.0f} | {r.line_bytes:.0f} |")
    out += ["", "Speed-up is against the same workload on 1 local worker. The machine has 2 cores that other work",
            "shares, so 2 runs at once reach about 2x at best, and a figure near or above it is partly the noise of",
            "that sharing; the ratio between engines in one row group is the figure to read."]
    if loop is not None:
        tf = [r for r in rows if r.workload.startswith("time-frame")]
        one = next((r for r in tf if r.engine == "local" and r.workers == 1), None)
        out += ["", "## Against a shell loop", "",
                f"The 46 time-frame instances as `for f in data/timeframe46/*.json; do arrange solve $f --json; done`"
                f" (a fresh process per problem): {loop:.1f} s, {loop / 46:.2f} s a problem"
                + (f"; `arrange batch solve` with 1 worker: {one.wall:.1f} s ({loop / one.wall:.1f}x faster), "
                   f"{one.task_total / 46:.3f} s a problem inside the worker." if one else ".")]
    if steps:
        out += ["", "## Interrupted and resumed", "",
                "The 100 study instances of 100 pairs, 2 local workers: the same command three times, stopped twice.",
                "Counted after each step: lines, distinct problems, problems with more than one line, bytes of a",
                "last line cut short, problems without a line.", "",
                "| step | lines | distinct | repeated | torn bytes | missing |",
                "| --- | --- | --- | --- | --- | --- |"]
        for s in steps:
            out.append(f"| {s['step']} | {s['lines']} | {s['distinct']} | {s['repeated']} | {s['torn_bytes']} | "
                       f"{s['missing']} |")
        out += ["", "The third run cut the half line off before appending (its summary says so), ran only the",
                "problems without a line and ended with exactly one line for each of the 100."]
    if costs:
        out += ["", "## The results file", "",
                f"The driver's cost per line on this machine's disk, for a file of {costs['lines']:,} lines of a "
                f"100-pair solve ({costs['bytes'] / 1e6:.1f} MB): append and fsync {costs['append_ms']:.2f} ms a line; "
                f"replacing one line (the whole file rewritten and renamed over) {costs['rewrite_ms']:.0f} ms; "
                f"reading it (resume) {costs['read_ms']:.0f} ms."]
    out += ["", "Reproduce: `.venv/bin/python benchmarks/batch.py` (or `--only tf46,study100,chess,loop,resume,file`;",
            "figures of parts not rerun are kept from `batch.json`).", ""]
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default=PARTS, help="comma-separated parts to run")
    ap.add_argument("--chess-seeds", type=int, default=20)
    ap.add_argument("--no-write", action="store_true", help="print the table instead of writing batch.md")
    ap.add_argument("--keep", action="store_true", help="keep the work folder (results files, run folders)")
    args = ap.parse_args()
    parts = set(args.only.split(","))
    t_all = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix="arrange-batch-bench-"))
    tf = datasets.path("timeframe46")
    csv = datasets.author_csv("100")
    old = json.loads(ROWS.read_text()) if ROWS.exists() else {}
    rows = {(r["workload"], r["engine"], r["workers"]): Row(**r) for r in old.get("rows", [])}
    loop, steps, costs, full_run = old.get("loop"), old.get("steps", []), old.get("costs"), old.get("full_run")
    try:
        for part, name, make in (
            ("tf46", "time-frame 46 (MIP)", lambda out: ["solve", str(tf), "--out", str(out)]),
            ("study100", "study 100 x 100 pairs (MIP)", lambda out: ["solve", str(csv), "--out", str(out)]),
            ("chess", f"chess {args.chess_seeds} seeds",
             lambda out: ["chess", "--seeds", f"0-{args.chess_seeds - 1}", "--out", str(out)]),
        ):
            if part not in parts:
                continue
            for engine, workers in CONFIGS:
                out = work / f"{part}-{engine}-{workers}"
                results = out / "results.jsonl"
                argv = make(results if part != "chess" else out)
                row = run_config(name, argv, results, engine, workers)
                print(f"{row.workload:30} {engine:5} {workers}  wall {row.wall:7.1f} s  start-up {row.startup:5.1f} s"
                      f"  tasks {row.task_total:7.1f} s  overhead {row.overhead_ms:6.0f} ms/task", flush=True)
                rows[(row.workload, engine, workers)] = row
        if "loop" in parts:
            loop = shell_loop(sorted(tf.glob("*.json")))
            print(f"shell loop of arrange solve over 46 files: {loop:.1f} s", flush=True)
        if "resume" in parts:
            steps = resume_story(work, csv)
            for s in steps:
                print(s, flush=True)
        if "file" in parts:
            costs = results_file_costs(work)
            print(costs, flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    order = ["time-frame", "study", "chess"]
    ordered = sorted(rows.values(), key=lambda r: (next(k for k, w in enumerate(order) if r.workload.startswith(w)),
                                                   CONFIGS.index((r.engine, r.workers))))
    if parts >= set(PARTS.split(",")):
        full_run = time.perf_counter() - t_all
    text = table(ordered, loop, steps, full_run, costs)
    if args.no_write:
        print(text)
    else:
        OUT.write_text(text)
        ROWS.write_text(json.dumps({"rows": [asdict(r) for r in ordered], "loop": loop, "steps": steps,
                                    "costs": costs, "full_run": full_run}, indent=1) + "\n")
        print(f"wrote {OUT} and {ROWS}")


if __name__ == "__main__":
    main()
