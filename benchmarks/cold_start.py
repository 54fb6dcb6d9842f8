"""Fresh-process start of `arrange solve` beside the bare interpreter, and the in-process solve of the same instances.

Each round runs every command once as a new process, in turn (so a busy machine slows them all alike), and
takes its wall time; the table gives the median over the rounds and the difference to `python -c "import
numpy"` (what any numpy program pays) and to `python -c pass`. The in-process column is the median of
`solve(problem)` after one warm-up call in this process. Writes benchmarks/cold_start.md.

    python benchmarks/cold_start.py              # 15 rounds
    python benchmarks/cold_start.py --runs 5     # quicker
"""

from __future__ import annotations

import argparse
import compileall
import os
import platform
import resource
import statistics as st
import subprocess
import sys
import time
from pathlib import Path

from arrange import datasets
from arrange.problem import Problem, load, load_author_csv
from arrange.solver import SolveParams, kernels_compiled, solve

HERE = Path(__file__).resolve().parent
TARGET = 0.35  # seconds above `python -c "import numpy"` allowed for every `arrange solve` row


def arrange_cmd() -> list[str]:
    """The installed `arrange` script beside this interpreter, else the module."""
    script = Path(sys.executable).with_name("arrange")
    return [str(script)] if script.exists() else [sys.executable, "-m", "arrange.cli"]


def instances() -> list[tuple[str, list[str], Problem]]:
    """(what it is, arrange solve arguments, problem) for a time-frame, a chess and a 100-pair instance, and two
    rearrangements (a tiny cycle through a buffer, a board reset)."""
    tf = datasets.path("timeframe46", "tf46_01.json")
    chess = datasets.path("typed", "chess", "chess_01.json")
    csv = datasets.author_csv("100")
    tiny = datasets.path("rearrange", "tiny", "rearrange_11_08.json")
    board = datasets.path("rearrange", "chess", "legal_1750_reset.json")
    return [
        ("time-frame, 16 items in sections", [str(tf)], load(tf)),
        ("chess, 32 pieces of 12 types", [str(chess)], load(chess)),
        ("100 pairs, one type", [str(csv), "--experiment", "1000"], load_author_csv(csv, 1000)),
        ("rearrangement, 4-cycle through a buffer", [str(tiny)], load(tiny)),
        ("rearrangement, a board reset (11 moves)", [str(board)], load(board)),
    ]


def shown(arg: str) -> str:
    """A path as the table shows it: relative to the data folder's parent when inside it."""
    try:
        return str(Path(arg).relative_to(datasets.root().parent))
    except ValueError:
        return arg


def fresh(cmd: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of one fresh process; it must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    took = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"cold_start: {' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()}")
    return took, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def in_process(p: Problem, runs: int) -> float:
    """Median seconds of `solve(p)` in this process, after one warm-up call."""
    solve(p, SolveParams())
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        solve(p, SolveParams())
        times.append(time.perf_counter() - t0)
    return st.median(times)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15, help="rounds of fresh processes (default 15)")
    ap.add_argument("--out", type=Path, default=HERE / "cold_start.md", help="table to write")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs: expected at least 1")
    arrange = arrange_cmd()
    py = sys.executable
    # bytecode as a regular install leaves it (pip compiles it; an editable install and PYTHONDONTWRITEBYTECODE=1
    # would otherwise make every process compile the package's sources)
    compileall.compile_dir(str(Path(datasets.__file__).parent), quiet=1)
    # (command as shown, what it is, the command, the problem for the in-process column)
    rows: list[tuple[str, str, list[str], Problem | None]] = [
        ('python -c "pass"', "bare interpreter", [py, "-c", "pass"], None),
        ('python -c "import numpy"', "bare interpreter with numpy", [py, "-c", "import numpy"], None),
        ("arrange chess --help", "the demo's help", [*arrange, "chess", "--help"], None),
    ]
    for what, solve_args, p in instances():
        rows.append((f"arrange solve {' '.join(shown(a) for a in solve_args)} --json", what,
                     [*arrange, "solve", *solve_args, "--json"], p))
    times: dict[str, list[float]] = {name: [] for name, _, _, _ in rows}
    cpu: dict[str, list[float]] = {name: [] for name, _, _, _ in rows}
    for _ in range(args.runs):
        for name, _, cmd, _ in rows:
            w, c = fresh(cmd)
            times[name].append(w)
            cpu[name].append(c)
    med = {name: st.median(v) for name, v in times.items()}
    med_cpu = {name: st.median(v) for name, v in cpu.items()}
    cpu_np = med_cpu['python -c "import numpy"']
    inproc = {name: in_process(p, args.runs) for name, _, _, p in rows if p is not None}
    base_np, base_pass = med['python -c "import numpy"'], med['python -c "pass"']

    lines = [
        "# Cold start: `arrange solve` as a fresh process",
        "",
        f"Written by `benchmarks/cold_start.py --runs {args.runs}` on "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; solver kernels compiled "
        f"ahead of time: {'yes' if kernels_compiled() else 'no (plain Python)'}. Load average at the end: "
        f"{' '.join(f'{x:.1f}' for x in os.getloadavg())} (the machine is shared).",
        "",
        f"Median wall time of {args.runs} fresh processes per command, run in turn; *above numpy* = the median minus "
        '`python -c "import numpy"`, the price any numpy program pays; target: every `arrange solve` row at most '
        f"{TARGET:.2f} s above it. In-process = median of `solve(problem)` after one warm-up call in one process "
        "(what a library user pays per solve). CPU = user + system seconds of the process (median), less sensitive "
        "to other load than the wall time. The package's bytecode is compiled first, as a regular install leaves it.",
        "",
        "| command | what | fresh process s | above numpy s | above `pass` s | CPU s | CPU above numpy s "
        "| in-process solve s | within target |",
        "|---|---|---:|---:|---:|---:|---:|---:|:---:|",
    ]
    for name, what, _, p in rows:
        ip = f"{inproc[name]:.3f}" if p is not None else ""
        ok = ("yes" if med[name] - base_np <= TARGET else "NO") if p is not None else ""
        lines.append(f"| `{name}` | {what} | {med[name]:.3f} | {med[name] - base_np:+.3f} | "
                     f"{med[name] - base_pass:+.3f} | {med_cpu[name]:.3f} | {med_cpu[name] - cpu_np:+.3f} | {ip} "
                     f"| {ok} |")
    lines += ["", "Every `arrange solve` row loads only what the problem needs (numpy, highspy and the compiled "
              "kernels; no numba, scipy, pulp or simulation packages; numpy.random only for a rearrangement's local "
              "search), and `arrange chess --help` loads none of them.",
              ""]
    args.out.write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
