"""Pick-and-place benchmark: seeded chess set-ups and packing scenes, executed with real finger grasps.

Item positions (and yaws) come from the simulator here, since perception is benchmarked on its
own; the plan never sees anything else of the ground truth. Success of a pick-and-place: the
object ends upright, inside its square or compartment, its centre within 5 mm of the target.

    .venv/bin/python benchmarks/pick_place.py            # 10 chess + 10 packing, writes pick_place.md
    .venv/bin/python benchmarks/pick_place.py --chess 2 --packing 2 --no-write
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arrange.execute import ExecuteParams, ExecutionLog, execute
from arrange.plan import Plan, make_plan
from arrange.scenes import SCENES
from arrange.scenes.rig import MIN_REACH  # the demos' scatter radius: the Panda pointing down reaches 0.28 m
from arrange.scenes.spec import SceneSpec
from arrange.sim.arm import Arm
from arrange.sim.scene import build, object_poses
from arrange.sim.world import World
from arrange.solver import SolveParams, solve

TOLERANCE = 0.005  # m, centre of the object to the centre of its slot
SETTLE_STEPS = 600  # 2.5 s of simulated time after building
OUT = Path(__file__).with_suffix(".md")


@dataclass(frozen=True)
class Move:
    """The scored result of one pick-and-place."""

    scene: str
    seed: int
    index: int
    type: str
    slot: str
    outcome: str
    attempts: int
    error_m: float
    upright: bool
    inside: bool
    success: bool
    cause: str


@dataclass(frozen=True)
class Run:
    """One scene: its scored moves, wall time of the execution and simulated seconds."""

    scene: str
    seed: int
    moves: tuple[Move, ...]
    wall_s: float
    cpu_s: float  # CPU time of this process during execution (independent of other load on the machine)
    sim_s: float
    log: ExecutionLog


def run_scene(name: str, seed: int, limit: int | None = None, params: ExecuteParams | None = None,
              spec: SceneSpec | None = None) -> Run:
    """Sample (or take) a scene, build it, plan the greedy tour from the true item positions, execute, score."""
    spec = spec or SCENES[name].sample(np.random.default_rng(seed), SCENES[name].config(r_min=MIN_REACH))
    with World() as world:
        built = build(world, spec)
        arm = Arm(world)
        world.step(SETTLE_STEPS)  # let the scene come to rest (resting bodies sleep) before timing starts
        poses = object_poses(world, built)
        problem = spec.problem([p.pos[:2] for p in poses], [o.type for o in spec.objects])
        tour = solve(problem, SolveParams(method="greedy")).tour
        if limit is not None:
            tour = tour[:limit]
        plan = make_plan(problem, tour, spec, item_yaw=[p.yaw for p in poses])
        t0, c0 = time.perf_counter(), time.process_time()
        log = execute(world, arm, plan, params)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        final = object_poses(world, built)
    return Run(name, seed, score(spec, plan, log, final), wall, cpu, log.sim_seconds, log)


def score(spec: SceneSpec, plan: Plan, log: ExecutionLog, final: tuple) -> tuple[Move, ...]:  # type: ignore[type-arg]
    """Judge every step by the objects' true final poses."""
    out = []
    slots = {s.name: s for s in spec.slots}
    for st, lg in zip(plan.steps, log.steps, strict=True):
        pose = final[st.item]
        sl = slots.get(st.slot)
        err = math.hypot(pose.pos[0] - st.place[0], pose.pos[1] - st.place[1])
        inside = sl is not None and (abs(pose.pos[0] - sl.pos[0]) <= sl.size[0] / 2
                                     and abs(pose.pos[1] - sl.pos[1]) <= sl.size[1] / 2
                                     and abs(pose.pos[2] - sl.pos[2]) <= 0.01)
        ok = lg.outcome == "placed" and pose.upright and inside and err <= TOLERANCE
        if ok:
            cause = ""
        elif lg.outcome != "placed":
            cause = f"{lg.outcome}: {lg.message}"
        elif not pose.upright:
            cause = f"placed but fell over (tilt {math.degrees(pose.tilt):.0f} deg)"
        elif not inside:
            cause = f"placed but ended outside its slot ({err * 1000:.1f} mm off)"
        else:
            cause = f"placed {err * 1000:.1f} mm off centre"
        out.append(Move(spec.name, spec.seed, st.index, st.type, st.slot, lg.outcome, lg.attempts, err,
                        pose.upright, inside, ok, cause))
    return tuple(out)


def summarize(runs: list[Run]) -> dict[str, float]:
    """Success rate, median and max placement error, wall and simulated seconds per pick-and-place."""
    moves = [m for r in runs for m in r.moves]
    n = len(moves)
    ok = sum(m.success for m in moves)
    placed_err = [m.error_m for m in moves if m.outcome == "placed"]
    return {
        "moves": float(n),
        "success": float(ok),
        "rate": ok / n if n else math.nan,
        "median_error_mm": 1000 * statistics.median(placed_err) if placed_err else math.nan,
        "p95_error_mm": 1000 * float(np.percentile(placed_err, 95)) if placed_err else math.nan,
        "wall_per_move": sum(r.wall_s for r in runs) / n if n else math.nan,
        "cpu_per_move": sum(r.cpu_s for r in runs) / n if n else math.nan,
        "sim_per_move": sum(r.sim_s for r in runs) / n if n else math.nan,
        "retries": float(sum(m.attempts - 1 for m in moves if m.attempts > 1)),
    }


def report(runs: list[Run], seconds: float) -> str:
    """The markdown results table with every failure listed."""
    lines = ["# Pick-and-place benchmark", "",
             "Seeded scenes, greedy tour, item positions from the simulator (perception is benchmarked",
             "separately), real finger grasps (friction only), no frames rendered. Success: the object",
             "ends upright inside its square/compartment with its centre within "
             f"{TOLERANCE * 1000:.0f} mm of the target.",
             "", f"Machine: {platform.machine()}, Python {platform.python_version()}; total wall {seconds:.0f} s.", "",
             "Wall time is measured while other jobs shared the machine; CPU time is this process's own.", "",
             "| set | scenes | pick-and-places | success | rate | median error (mm) | p95 error (mm) | "
             "wall s / move | CPU s / move | sim s / move | retries |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    groups = {"chess": [r for r in runs if r.scene == "chess"], "pack": [r for r in runs if r.scene == "pack"]}
    groups["all"] = runs
    for g, rs in groups.items():
        if not rs:
            continue
        s = summarize(rs)
        lines.append(f"| {g} | {len(rs)} | {int(s['moves'])} | {int(s['success'])} | {100 * s['rate']:.2f} % | "
                     f"{s['median_error_mm']:.2f} | {s['p95_error_mm']:.2f} | {s['wall_per_move']:.3f} | "
                     f"{s['cpu_per_move']:.3f} | {s['sim_per_move']:.2f} | {int(s['retries'])} |")
    lines += ["", "## Per scene", "", "| scene | seed | moves | success | max error (mm) | wall s | CPU s | sim s |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in runs:
        worst = max((m.error_m for m in r.moves if m.outcome == "placed"), default=math.nan)
        lines.append(f"| {r.scene} | {r.seed} | {len(r.moves)} | {sum(m.success for m in r.moves)} | "
                     f"{1000 * worst:.2f} | {r.wall_s:.1f} | {r.cpu_s:.1f} | {r.sim_s:.1f} |")
    fails = [m for r in runs for m in r.moves if not m.success]
    lines += ["", "## Failures", ""]
    if not fails:
        lines.append("None.")
    else:
        lines += ["| scene | seed | step | type | slot | cause |", "| --- | --- | --- | --- | --- | --- |"]
        for m in fails:
            lines.append(f"| {m.scene} | {m.seed} | {m.index} | {m.type} | {m.slot} | {m.cause} |")
    lines += ["", "Reproduce: `.venv/bin/python benchmarks/pick_place.py`", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chess", type=int, default=10, help="number of chess set-ups (seeds 0..n-1)")
    ap.add_argument("--packing", type=int, default=10, help="number of packing scenes (seeds 0..n-1)")
    ap.add_argument("--no-write", action="store_true", help="print the table instead of writing pick_place.md")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    runs = []
    for name, count in (("chess", args.chess), ("pack", args.packing)):
        for seed in range(count):
            r = run_scene(name, seed)
            runs.append(r)
            s = summarize([r])
            print(f"{name} seed {seed}: {int(s['success'])}/{int(s['moves'])} ok, "
                  f"median {s['median_error_mm']:.2f} mm, "
                  f"{s['wall_per_move']:.3f} s wall / move, {s['cpu_per_move']:.3f} s CPU / move, "
                  f"{s['sim_per_move']:.2f} s sim / move", flush=True)
            for m in r.moves:
                if not m.success:
                    print(f"   step {m.index} {m.type} -> {m.slot}: {m.cause}", flush=True)
    text = report(runs, time.perf_counter() - t0)
    if args.no_write:
        print(text)
    else:
        OUT.write_text(text)
        print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
