"""Perception benchmark: seeded chess and packing scenes and full trays, noise off and on, against ground truth.

Reports classification errors, world-xy position error of object centres and time per frame
(detect + locate), with render time separately. Writes `benchmarks/perception.md`.

    .venv/bin/python benchmarks/perception.py            # 20 chess + 20 packing scenes + 20 full trays
    .venv/bin/python benchmarks/perception.py --scenes 3 # a quick look
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from arrange.perception import DetectParams, detect, locate
from arrange.scenes import SCENES
from arrange.scenes.kinds import TRAY_INNER
from arrange.scenes.rig import overhead_camera
from arrange.scenes.spec import SceneObject, SceneSpec
from arrange.sim.camera import CameraNoise, render
from arrange.sim.scene import build, object_poses
from arrange.sim.world import World

MATCH_RADIUS = 0.02  # a perceived object within 2 cm of a true one is that object


@dataclass
class SceneResult:
    """Per-scene tallies of one benchmark run."""

    objects: int = 0
    found: int = 0
    wrong_class: int = 0
    unknown: int = 0
    extra: int = 0
    errors_m: list[float] = field(default_factory=list)
    confusions: list[str] = field(default_factory=list)
    render_s: float = 0.0
    perceive_s: float = 0.0
    perceive_cpu_s: float = 0.0


FULL_TRAY = "pack, full tray"  # every compartment holds an object of its class, anywhere in it, at any yaw


def full_tray(sspec: SceneSpec, rng: np.random.Generator) -> SceneSpec:
    """The packing scene with an object of its class in every typed compartment (and nothing else): each at a
    random yaw, its base centre anywhere that keeps its circumscribed circle 1 mm inside the walls."""
    objs = []
    for s in sspec.slots:
        kind = sspec.kinds.get(s.type)
        if kind is None:
            continue
        r = (TRAY_INNER - kind.max_width) / 2 - 0.001
        a, rho = rng.uniform(0.0, 2 * math.pi), r * math.sqrt(rng.uniform())
        objs.append(SceneObject(s.type, (s.pos[0] + rho * math.cos(a), s.pos[1] + rho * math.sin(a), s.pos[2]),
                                float(rng.uniform(-math.pi, math.pi))))
    return replace(sspec, objects=tuple(objs))


def evaluate(scene: str, seed: int, noisy: bool, spec=None, cal=None) -> SceneResult:  # type: ignore[no-untyped-def]
    """Build one seeded scene, render it, perceive it, and compare with the simulator's ground truth."""
    spec = spec or overhead_camera()
    ss = np.random.SeedSequence([seed, 1 if noisy else 0])
    scene_rng, noise_rng = (np.random.default_rng(s) for s in ss.spawn(2))
    sc = SCENES["pack" if scene == FULL_TRAY else scene]
    cfg = sc.config(scatter_all=True) if scene == "chess" else sc.config()
    sspec = sc.sample(scene_rng, cfg)
    if scene == FULL_TRAY:
        sspec = full_tray(sspec, scene_rng)
    res = SceneResult()
    with World() as w:
        built = build(w, sspec)
        truth = object_poses(w, built)
        t0 = time.perf_counter()
        frame = render(w, spec, CameraNoise.typical() if noisy else None, noise_rng if noisy else None)
        t1 = time.perf_counter()
    params = DetectParams(classes=tuple(sorted(sspec.kinds)), calibration=cal)
    t2, c2 = time.perf_counter(), time.process_time()
    pieces = locate(detect(frame, params), spec, cal)
    t3, c3 = time.perf_counter(), time.process_time()
    res.render_s, res.perceive_s, res.perceive_cpu_s = t1 - t0, t3 - t2, c3 - c2
    true_xy = np.array([p.pos[:2] for p in truth])
    true_t = [ob.type for ob in sspec.objects]
    seen = [(p.xy, p.type) for p in pieces.pieces] + [(u.xy, None) for u in pieces.unknown]
    res.objects = len(true_t)
    if seen:
        seen_xy = np.array([s[0] for s in seen])
        cost = np.linalg.norm(true_xy[:, None, :] - seen_xy[None, :, :], axis=2)
        rows, cols = linear_sum_assignment(cost)
        matched = set()
        for r, c in zip(rows, cols, strict=True):
            if cost[r, c] > MATCH_RADIUS:
                continue
            matched.add(c)
            res.found += 1
            res.errors_m.append(float(cost[r, c]))
            t = seen[c][1]
            if t is None:
                res.unknown += 1
                res.confusions.append(f"{true_t[r]}->unknown")
            elif t != true_t[r]:
                res.wrong_class += 1
                res.confusions.append(f"{true_t[r]}->{t}")
        res.extra = len(seen) - len(matched)
    return res


def run(scene: str, n: int, noisy: bool, first_seed: int) -> dict:
    """Aggregate `n` seeded scenes."""
    tot = SceneResult()
    per_frame, per_frame_cpu, renders = [], [], []
    evaluate(scene, first_seed, noisy)  # warm-up: loads the calibration and the per-camera ray tables once
    for s in range(first_seed, first_seed + n):
        r = evaluate(scene, s, noisy)
        tot.objects += r.objects
        tot.found += r.found
        tot.wrong_class += r.wrong_class
        tot.unknown += r.unknown
        tot.extra += r.extra
        tot.errors_m += r.errors_m
        tot.confusions += [f"seed {s}: {c}" for c in r.confusions]
        per_frame.append(r.perceive_s)
        per_frame_cpu.append(r.perceive_cpu_s)
        renders.append(r.render_s)
    e = np.array(tot.errors_m) * 1000 if tot.errors_m else np.array([np.nan])
    return {
        "scene": scene, "noise": "on" if noisy else "off", "scenes": n, "objects": tot.objects,
        "missed": tot.objects - tot.found, "extra": tot.extra, "wrong_class": tot.wrong_class,
        "unknown": tot.unknown,
        "class_error_pct": 100.0 * (tot.objects - tot.found + tot.wrong_class + tot.unknown) / max(1, tot.objects),
        "median_mm": float(np.median(e)), "p95_mm": float(np.percentile(e, 95)), "max_mm": float(np.max(e)),
        "perceive_ms_median": 1000 * float(np.median(per_frame)), "perceive_ms_max": 1000 * float(np.max(per_frame)),
        "perceive_cpu_ms_median": 1000 * float(np.median(per_frame_cpu)),
        "render_ms_median": 1000 * float(np.median(renders)), "confusions": tot.confusions,
    }


def resolution_sweep(n: int, first_seed: int, sizes: tuple[tuple[int, int], ...]) -> list[dict]:
    """Chess scenes (noise off) at several overhead resolutions, each with its own fresh calibration."""
    from arrange.perception.calibrate import CalibrateConfig, collect_samples, fit, scene_kinds

    out = []
    kinds, shapes = scene_kinds()
    for w, h in sizes:
        spec = overhead_camera(w, h)
        cal = fit(collect_samples(kinds, spec, CalibrateConfig()), spec, list(kinds), shapes, verbose=False)
        errs, wrong, renders = [], 0, []
        for s in range(first_seed, first_seed + n):
            r = evaluate("chess", s, False, spec, cal)
            errs += r.errors_m
            wrong += r.objects - r.found + r.wrong_class + r.unknown
            renders.append(r.render_s)
        e = np.array(errs) * 1000
        out.append({"size": f"{w}x{h}", "mm_per_px": 1000 * spec.eye[2] / spec.focal, "objects": 32 * n,
                    "class_errors": wrong, "median_mm": float(np.median(e)), "max_mm": float(np.max(e)),
                    "render_ms": 1000 * float(np.median(renders))})
    return out


def table(rows: list[dict]) -> str:
    """Markdown table of the aggregated rows."""
    head = ("| scene | noise | scenes | objects | missed | extra | wrong class | unknown | class errors % "
            "| median mm | p95 mm | max mm | detect+locate wall ms (median / max) | detect+locate CPU ms (median) "
            "| render ms (median) |")
    lines = [head, "|" + "---|" * 15]
    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['noise']} | {r['scenes']} | {r['objects']} | {r['missed']} | {r['extra']} | "
            f"{r['wrong_class']} | {r['unknown']} | {r['class_error_pct']:.2f} | {r['median_mm']:.2f} | "
            f"{r['p95_mm']:.2f} | {r['max_mm']:.2f} | {r['perceive_ms_median']:.1f} / {r['perceive_ms_max']:.1f} | "
            f"{r['perceive_cpu_ms_median']:.1f} | {r['render_ms_median']:.0f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", type=int, default=20, help="seeded scenes per scene type and noise setting")
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--out", default=str(Path(__file__).with_suffix(".md")), help="markdown result file ('' = none)")
    ap.add_argument("--sweep", type=int, default=5, help="chess scenes per resolution in the sweep (0: skip)")
    args = ap.parse_args(argv)
    rows = []
    for scene in ("chess", "pack", FULL_TRAY):
        for noisy in (False, True):
            rows.append(run(scene, args.scenes, noisy, args.first_seed))
            r = rows[-1]
            print(f"{scene:8s} noise {r['noise']:3s}: class errors {r['class_error_pct']:.2f} % "
                  f"({r['wrong_class']} wrong, {r['unknown']} unknown, {r['missed']} missed, {r['extra']} extra), "
                  f"xy error median {r['median_mm']:.2f} / max {r['max_mm']:.2f} mm, "
                  f"detect+locate {r['perceive_ms_median']:.1f} ms (CPU {r['perceive_cpu_ms_median']:.1f}), "
                  f"render {r['render_ms_median']:.0f} ms", flush=True)
            for c in r["confusions"]:
                print("   ", c)
    md = table(rows)
    print(md)
    sweep_md = []
    if args.sweep > 0:
        sweep = resolution_sweep(args.sweep, args.first_seed, ((640, 340), (768, 408), (1024, 544)))
        sweep_md = ["Resolution sweep (chess, noise off, each resolution with its own calibration, "
                    f"{args.sweep} scenes): why the default is 1024x544.", "",
                    "| overhead size | mm per pixel on the table | objects | class errors | median mm | max mm "
                    "| render ms (median) |", "|---|---|---|---|---|---|---|"]
        sweep_md += [f"| {r['size']} | {r['mm_per_px']:.2f} | {r['objects']} | {r['class_errors']} | "
                     f"{r['median_mm']:.2f} | {r['max_mm']:.2f} | {r['render_ms']:.0f} |" for r in sweep]
        sweep_md.append("")
        print("\n".join(sweep_md))
    if args.out:
        spec = overhead_camera()
        noise = CameraNoise.typical()
        conf = [f"- {r['scene']} noise {r['noise']}: {c}" for r in rows for c in r["confusions"]] or ["- none"]
        text = "\n".join([
            "# Perception benchmark",
            "",
            f"Command: `.venv/bin/python benchmarks/perception.py --scenes {args.scenes} --first-seed "
            f"{args.first_seed}`. Chess scenes scatter the whole 32-piece set; packing scenes use their "
            f"default config; in the \"{FULL_TRAY}\" scenes every compartment of the packing scene's tray holds "
            "an object of its class, at a random yaw and anywhere in it that keeps the object 1 mm from the walls "
            "(the tray as a packing run ends). Ground truth (simulator poses) is used only to score.",
            "",
            f"Camera: overhead {spec.width}x{spec.height}, vertical fov {spec.fov_deg:.1f} deg, eye at "
            f"z = {spec.eye[2]} m. Noise on: depth sigma {noise.depth_sigma * 1000:.1f} mm, pose error "
            f"{noise.pose_pos_sigma * 1000:.1f} mm / {noise.pose_rot_sigma_deg} deg, light jitter "
            f"{noise.light_jitter}, colour sigma {noise.rgb_sigma}. Machine: "
            f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}.",
            "",
            "Class errors count missed, unknown and wrongly classified objects over all objects. Position error is "
            "the world-xy distance between the perceived and the true base centre of each found object. "
            "Detect+locate time is wall time per frame (the machine is shared, so it varies with load) and the "
            "process CPU time for the same work; rendering (TinyRenderer) is timed separately.",
            "",
            "Method: median-filtered metric depth -> world height map; the background (table, board, tray floor, "
            f"belt) is the grey opening of the height map with a {100 * DetectParams().background_size:.1f} cm "
            "window; pixels more than 1.8 cm above it are "
            "object cores, lower ones within reach form feet; all are back-projected and binned into a 2 mm "
            "top-view grid where cores are labelled and touching ones split at the neck between distance peaks; "
            "per object: height percentiles, footprint and top-cap radius, colour relative to the table; class = "
            "nearest calibrated Gaussian (`python -m arrange.perception.calibrate`), unknown below 0.9 posterior or "
            "far from all; centre = top-cap centroid or a fixed-radius circle fit to the foot rim (per shape, as "
            "calibrated), less a calibrated radial perspective bias.",
            "",
            md,
            "",
            "Misclassifications and unknowns:",
            "",
            *conf,
            "",
            *sweep_md,
        ])
        Path(args.out).write_text(text)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
