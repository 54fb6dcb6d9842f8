"""Two checkouts of arrange side by side on the same instances: optima, proofs and times, instance by instance.

    .venv/bin/python benchmarks/side_by_side.py --base ../arrange-old --sets tf46 chess 32_ic 100 [--limit K]

For a change of shape that must keep every figure: each checkout gets one long-lived worker process (its own
tree first on sys.path, its own compiled kernels), and every instance goes to both in turn, the order swapped
from one instance to the next, so that both meet the same load on a shared machine. Per set: instances proven
optimal by each, costs equal to 1e-6, mean / median / max time, and the geometric mean of the per-instance time
ratio (head / base). Writes benchmarks/side_by_side.md (--out). `--worker` is the inner mode, not for users.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
TYPED = ("chess", "packing", "conveyor")


def _worker() -> int:
    """Read `set|key|time_limit` lines, answer each with one JSON line (the tree is the first on sys.path)."""
    from arrange.datasets import author_csv
    from arrange.problem import load, load_author_all
    from arrange.solver import SolveParams, solve

    study: dict[str, dict] = {}
    for line in sys.stdin:
        name, key, limit = line.rstrip("\n").split("|")
        if name == "tf46" or name in TYPED:
            problem = load(key)
        else:
            if name not in study:
                study[name] = load_author_all(author_csv(name))
            problem = study[name][int(key)]
        t0 = time.perf_counter()
        sol = solve(problem, SolveParams(method="mip", time_limit=float(limit)))
        print(json.dumps({"status": sol.status, "cost": sol.cost, "bound": sol.bound,
                          "s": time.perf_counter() - t0}), flush=True)
    return 0


def _jobs(sets: list[str], limit: int | None) -> list[tuple[str, str]]:
    sys.path.insert(0, str(REPO))
    from arrange import datasets
    from arrange.problem import load_author_all

    out: list[tuple[str, str]] = []
    for name in sets:
        if name == "tf46":
            files = sorted(datasets.path("timeframe46").glob("tf46_*.json"))
        elif name in TYPED:
            files = sorted(datasets.path("typed", name).glob("*.json"))
        else:
            keys = sorted(load_author_all(datasets.author_csv(name)))
            out += [(name, str(k)) for k in keys[:limit]]
            continue
        out += [(name, str(f)) for f in files[:limit]]
    return out


def _start(tree: Path) -> subprocess.Popen[str]:
    python = tree / ".venv" / "bin" / "python"
    return subprocess.Popen([str(python if python.exists() else sys.executable), str(Path(__file__).resolve()),
                             "--worker"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=tree,
                            env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"})


def _ask(w: subprocess.Popen[str], job: str) -> dict:
    assert w.stdin is not None and w.stdout is not None
    w.stdin.write(job + "\n")
    w.stdin.flush()
    line = w.stdout.readline()
    if not line:
        raise RuntimeError(f"a worker ended early (exit {w.poll()}) on {job}")
    return json.loads(line)


def table(rows: list[tuple[str, dict, dict]], base: Path, head: Path, wall: float) -> str:
    lines = ["# Two checkouts side by side", "",
             f"base `{base}`, head `{head}`; every instance solved by both "
             "(`solve(problem, SolveParams(method='mip'))`), in turn, the order swapped each instance. "
             f"Machine: {platform.machine()}, Python "
             f"{platform.python_version()}, 2 shared cores; {wall:.0f} s in all.", "",
             "| set | instances | proven base / head | same cost (1e-6) | mean s base / head | median s base / head | "
             "max s base / head | time head / base (geo-mean) |", "|---|---:|---|---|---|---|---|---:|"]
    for name in dict.fromkeys(r[0] for r in rows):
        group = [(b, h) for s, b, h in rows if s == name]
        tb, th = [b["s"] for b, _ in group], [h["s"] for _, h in group]
        same = sum(abs(b["cost"] - h["cost"]) <= 1e-6 * max(1.0, abs(b["cost"])) for b, h in group)
        ratio = math.exp(statistics.mean(math.log(y / x) for x, y in zip(tb, th, strict=True)))
        lines.append(f"| {name} | {len(group)} | {sum(b['status'] == 'optimal' for b, _ in group)} / "
                     f"{sum(h['status'] == 'optimal' for _, h in group)} | {same} / {len(group)} | "
                     f"{statistics.mean(tb):.3f} / {statistics.mean(th):.3f} | "
                     f"{statistics.median(tb):.3f} / {statistics.median(th):.3f} | {max(tb):.2f} / {max(th):.2f} | "
                     f"{ratio:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--base", type=Path, help="the other checkout (built: its .venv and compiled kernels)")
    ap.add_argument("--head", type=Path, default=REPO, help="this checkout (default)")
    ap.add_argument("--sets", nargs="+", default=["tf46", "chess", "packing", "conveyor", "32_ic", "32_xq", "100"],
                    help="tf46, chess, packing, conveyor, or a study size tag (32_ic, 32_xq, 100, 200, 300)")
    ap.add_argument("--limit", type=int, default=None, help="only the first K instances of each set")
    ap.add_argument("--time-limit", type=float, default=120.0, help="seconds per solve (default 120)")
    ap.add_argument("--out", type=Path, default=HERE / "side_by_side.md")
    args = ap.parse_args(argv)
    if args.worker:
        return _worker()
    if args.base is None or not (args.base / "arrange").is_dir():
        ap.error(f"--base: {args.base} is not an arrange checkout")
    t0 = time.perf_counter()
    wb, wh = _start(args.base.resolve()), _start(args.head.resolve())
    rows: list[tuple[str, dict, dict]] = []
    for k, (name, key) in enumerate(_jobs(args.sets, args.limit)):
        job = f"{name}|{key}|{args.time_limit}"
        if k % 2 == 0:
            b, h = _ask(wb, job), _ask(wh, job)
        else:
            h, b = _ask(wh, job), _ask(wb, job)
        rows.append((name, b, h))
        print(f"{name} {Path(key).name}: {b['status']} {b['cost']:.6f} {b['s']:.3f} s | {h['status']} "
              f"{h['cost']:.6f} {h['s']:.3f} s", flush=True)
    text = table(rows, args.base, args.head, time.perf_counter() - t0)
    args.out.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
