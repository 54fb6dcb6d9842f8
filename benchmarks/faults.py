"""Fault benchmark: for each kind of fault, seeded chess (full set) and packing runs, against the same seeds without.

    .venv/bin/python benchmarks/faults.py [--seeds 30] [--kinds knock slip steal intrude blind] [--workers 2]

Every run plans from where everything stands (the demos' occupancy mode, which faults imply); the baseline is
the same seed in that mode without faults. Per scene and kind: runs ending correct where the target was still
reachable (every kind but `steal`), false "correct" verdicts (a correct verdict on a wrong final state, read
against the independent ground-truth check: target 0), honest verdicts where it was not reachable (a theft: not
correct, and both readings name what is missing), and the extra moves, arm time and wall time against the
baseline. A mixed row gives each run two faults of different kinds, drawn from its seed. Writes
benchmarks/faults.md (and faults.json).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from arrange.faults import KINDS  # noqa: E402
from arrange.problem import write_text_atomic  # noqa: E402

SCENES = ("chess", "pack")
TARGET_RECOVERED = 0.97


@dataclass(frozen=True)
class Run:
    """One run's outcome (faults "" for a baseline run)."""

    scene: str
    seed: int
    faults: str
    correct: bool
    truth_correct: bool
    honest: bool
    moves: int
    sim_s: float
    wall: float
    noticed: int
    injected: int
    error: str
    applied: int = -1  # faults the injector could apply (-1: not recorded, runs kept from before it was)


def _one(job: tuple[str, int, str]) -> Run:
    from arrange.pipeline import run_demo
    from arrange.runs import DemoConfig

    scene, seed, faults = job
    t0 = time.perf_counter()
    r = run_demo(DemoConfig(demo=scene, seed=seed, faults=faults, occupancy=True))
    wall = time.perf_counter() - t0
    v = r.verdict
    truth = bool(v and v.ground_truth.correct)
    named = bool(v) and any("missing" in p or "not in a" in p or "want" in p for p in v.perceived.problems) and any(
        "missing" in p or "not in a" in p or "want" in p or "neither" in p for p in v.ground_truth.problems)
    honest = (not r.correct) and named
    return Run(scene, seed, faults, r.correct, truth, honest, len(r.moves), sum(m.sim_seconds for m in r.moves), wall,
               sum(f.noticed is not None for f in r.faults), len(r.faults), r.error[:80],
               sum(f.applied for f in r.faults))


def mixed(seed: int) -> str:
    """Two faults of different kinds for a seed, drawn from it."""
    rng = np.random.default_rng(10_000 + seed)
    a, b = rng.choice(len(KINDS), size=2, replace=False)
    return f"{KINDS[int(a)]},{KINDS[int(b)]}"


def applied(group: list[Run]) -> str:
    """Faults applied of those injected, or "-" when some runs were kept from before it was recorded."""
    if any(r.applied < 0 for r in group):
        return "-"
    return f"{sum(r.applied for r in group)} / {sum(r.injected for r in group)}"


def summarise(runs: list[Run], seeds: int, kinds: list[str]) -> str:
    base = {(r.scene, r.seed): r for r in runs if not r.faults}
    lines = ["# Faults during a run: detected, recovered, never a false \"correct\"", "",
             f"{seeds} seeds per scene and kind; chess = the full 32-piece set-up, pack = 12 objects of 4 classes; "
             "both in occupancy mode (every object planned from where it stands). Recovered = correct by perception "
             "and ground truth, among runs whose target was still reachable (no theft). False correct = a correct "
             "verdict while the ground-truth check finds the state wrong (target 0). Honest = not correct, and both "
             "readings name what is missing. Applied = faults the injector could put into the world (a knock needs "
             "a free flat spot 2-6 cm away that no wall or object reaches into, a theft an object still needed, an "
             "intrusion a free target spot; otherwise the world is left exactly as it was). Extra moves / arm time "
             "/ wall: mean against the same seed without faults.", "",
             "| scene | faults | runs | recovered (reachable) | false correct | honest (not reachable) | applied | "
             "noticed | extra moves | extra arm s | extra wall s |",
             "|---|---|---:|---|---:|---|---|---|---:|---:|---:|"]
    rows = [(k, [r for r in runs if r.faults == k or (k == "mixed" and "," in r.faults)]) for k in [*kinds, "mixed"]]
    for scene in SCENES:
        b = [r for r in runs if r.scene == scene and not r.faults]
        if b:
            lines.append(f"| {scene} | none (baseline) | {len(b)} | {sum(r.correct for r in b)} / {len(b)} | "
                         f"{sum(r.correct and not r.truth_correct for r in b)} | - | - | - | - | - | - |")
        for k, group in rows:
            g = [r for r in group if r.scene == scene]
            if not g:
                continue
            reach = [r for r in g if "steal" not in r.faults]
            unreach = [r for r in g if "steal" in r.faults]
            rec = f"{sum(r.correct for r in reach)} / {len(reach)}" if reach else "-"
            hon = f"{sum(r.honest for r in unreach)} / {len(unreach)}" if unreach else "-"
            pairs = [(r, base[(r.scene, r.seed)]) for r in g if (r.scene, r.seed) in base]
            dm = statistics.mean(r.moves - q.moves for r, q in pairs) if pairs else float("nan")
            ds = statistics.mean(r.sim_s - q.sim_s for r, q in pairs) if pairs else float("nan")
            dw = statistics.mean(r.wall - q.wall for r, q in pairs) if pairs else float("nan")
            lines.append(f"| {scene} | {k} | {len(g)} | {rec} | {sum(r.correct and not r.truth_correct for r in g)} | "
                         f"{hon} | {applied(g)} | {sum(r.noticed for r in g)} / {sum(r.injected for r in g)} | "
                         f"{dm:+.1f} | {ds:+.1f} | {dw:+.1f} |")
    bad = [r for r in runs if r.faults and "steal" not in r.faults and not r.correct]
    if bad:
        lines += ["", "Runs not recovered:", ""]
        lines += [f"- {r.scene} seed {r.seed} ({r.faults}): {r.error or 'wrong final state'}" for r in bad]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30, help="seeds per scene and kind (default 30)")
    ap.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=SCENES)
    ap.add_argument("--no-mixed", action="store_true", help="leave out the row with two faults per run")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "faults.md"))
    ap.add_argument("--keep", metavar="JSON", help="runs of an earlier invocation (its faults.json) to keep in the "
                    "table: those of kinds and baselines not run again (the same --seeds)")
    ap.add_argument("--no-baseline", action="store_true", help="run no baselines (with --keep: keep its own)")
    args = ap.parse_args(argv)
    jobs = [] if args.no_baseline else [(sc, s, "") for sc in args.scenes for s in range(args.seeds)]
    jobs += [(sc, s, k) for k in args.kinds for sc in args.scenes for s in range(args.seeds)]
    if not args.no_mixed:
        jobs += [(sc, s, mixed(s)) for sc in args.scenes for s in range(args.seeds)]
    t0 = time.perf_counter()
    runs: list[Run] = []
    kept: list[Run] = []
    if args.keep:
        again = set(jobs)
        kept = [r for r in (Run(**d) for d in json.loads(Path(args.keep).read_text()))
                if (r.scene, r.seed, r.faults) not in again and r.seed < args.seeds]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for r in pool.map(_one, jobs):
            runs.append(r)
            print(f"{r.scene} seed {r.seed} [{r.faults or 'none'}]: correct {r.correct}, {r.moves} moves, "
                  f"{r.wall:.0f} s {r.error}", flush=True)
    runs = kept + runs
    kinds = [k for k in KINDS if any(r.faults == k for r in runs)]
    text = summarise(runs, args.seeds, kinds)
    text += (f"\n\nMachine: {platform.machine()}, Python {platform.python_version()}, {args.workers} runs at a time on "
             f"2 shared cores; {len(runs) - len(kept)} runs in {time.perf_counter() - t0:.0f} s"
             + (f", {len(kept)} more kept from an earlier invocation (`--keep`)" if kept else "") + ".\n\n"
             f"Reproduce: `.venv/bin/python benchmarks/faults.py --seeds {args.seeds}`.\n")
    write_text_atomic(Path(args.out), text)
    write_text_atomic(Path(args.out).with_suffix(".json"), json.dumps([asdict(r) for r in runs], indent=0))
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
