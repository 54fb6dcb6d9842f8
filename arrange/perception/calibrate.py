"""Calibrate the classifier: render every asset at many places and yaws, store its feature statistics.

Run `python -m arrange.perception.calibrate` after changing the assets or the camera; it rewrites
`arrange/perception/calibration.json`. The calibration set-up (which asset stands where) is known by
construction, like a calibration target; the scenes' ground truth is never used.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from arrange.perception.classify import CALIBRATION_FILE, STD_FLOOR, Calibration
from arrange.perception.detect import FEATURES, DetectParams, detect
from arrange.sim.camera_model import CameraSpec, Frame, overhead_camera


@dataclass(frozen=True)
class CalibrateConfig:
    """How many renders and where: positions on a grid with random jitter, yaws uniform."""

    renders_clean: int = 4
    renders_noisy: int = 4
    spacing: float = 0.11  # grid pitch (m): far enough apart that perspective never makes two overlap
    x_range: tuple[float, float] = (0.15, 0.75)
    y_range: tuple[float, float] = (-0.75, 0.75)
    jitter: float = 0.02
    seed: int = 20261213

    def __post_init__(self) -> None:
        if self.renders_clean < 1 or self.renders_noisy < 0:
            raise ValueError(f"renders_clean/renders_noisy: expected >= 1 and >= 0, got "
                             f"{self.renders_clean!r}, {self.renders_noisy!r}")
        if not (0.06 <= self.spacing <= 0.5):
            raise ValueError(f"spacing: expected 0.06..0.5 m, got {self.spacing!r}")


def grid_positions(cfg: CalibrateConfig) -> np.ndarray:
    """Grid points (N x 2) covering the camera's workspace."""
    xs = np.arange(cfg.x_range[0], cfg.x_range[1] + 1e-9, cfg.spacing)
    ys = np.arange(cfg.y_range[0], cfg.y_range[1] + 1e-9, cfg.spacing)
    return np.array([(x, y) for x in xs for y in ys])


def _render_layout(urdfs: Sequence[str], xy: np.ndarray, yaw: np.ndarray, spec: CameraSpec,
                   noisy: bool, rng: np.random.Generator) -> Frame:
    """Build a world with the table and the given objects, render it once."""
    from arrange.sim.camera import CameraNoise, render
    from arrange.sim.world import World

    with World() as w:
        w.add_table()
        for path, (x, y), a in zip(urdfs, xy, yaw, strict=True):
            w.load_urdf(path, (float(x), float(y), 0.0), (0.0, 0.0, math.sin(a / 2), math.cos(a / 2)))
        return render(w, spec, CameraNoise.typical() if noisy else None, rng if noisy else None)


def collect_samples(kinds: Mapping[str, str], spec: CameraSpec, cfg: CalibrateConfig) -> dict[str, np.ndarray]:
    """Feature vectors per type from the calibration renders (each detection matched to the known layout)."""
    rng = np.random.default_rng(cfg.seed)
    grid = grid_positions(cfg)
    types = list(kinds)
    samples: dict[str, list[np.ndarray]] = {t: [] for t in types}
    # a broad placeholder calibration so that detection runs; only the features are used here
    bootstrap = Calibration(types=("any",), features=FEATURES, mean=np.zeros((1, len(FEATURES))),
                            std=np.ones((1, len(FEATURES))) * 1e3)
    params = DetectParams(calibration=bootstrap)
    for r in range(cfg.renders_clean + cfg.renders_noisy):
        reps = math.ceil(len(grid) / len(types))
        assign = rng.permutation(np.tile(np.arange(len(types)), reps))[: len(grid)]
        xy = grid + rng.uniform(-cfg.jitter, cfg.jitter, grid.shape)
        yaw = rng.uniform(-math.pi, math.pi, len(grid))
        frame = _render_layout([kinds[types[a]] for a in assign], xy, yaw, spec, r >= cfg.renders_clean, rng)
        dets = detect(frame, params)
        from arrange.perception.locate import object_centre

        for det in dets.items:
            c = object_centre(det, spec)[:2]
            k = int(np.argmin(np.linalg.norm(xy - c, axis=1)))
            if np.linalg.norm(xy[k] - c) < 0.01 and not det.partial:
                samples[types[assign[k]]].append(det.features)
    return {t: np.array(v) for t, v in samples.items()}


def fit(samples: Mapping[str, np.ndarray], spec: CameraSpec) -> Calibration:
    """Mean and spread (with floors) of each feature per type."""
    types = tuple(samples)
    for t in types:
        if len(samples[t]) < 5:
            raise RuntimeError(f"calibration: only {len(samples[t])} samples of {t!r}; is the asset visible?")
    floor = np.array([STD_FLOOR[f] for f in FEATURES])
    mean = np.array([samples[t].mean(axis=0) for t in types])
    std = np.array([np.maximum(samples[t].std(axis=0), floor) for t in types])
    cam = {"width": spec.width, "height": spec.height, "fov_deg": spec.fov_deg, "eye": list(spec.eye),
           "target": list(spec.target)}
    return Calibration(types, FEATURES, mean, std, tuple(len(samples[t]) for t in types), cam)


def scene_kinds() -> dict[str, str]:
    """Every type of every scene with its asset: the 12 chess pieces and the packing classes."""
    from arrange.scenes.kinds import CHESS_KINDS, PACK_KINDS

    return {t: k.urdf for t, k in {**CHESS_KINDS, **PACK_KINDS}.items()}


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m arrange.perception.calibrate", description=__doc__)
    ap.add_argument("--out", default=str(CALIBRATION_FILE), help="where to write the calibration JSON")
    ap.add_argument("--renders", type=int, default=4, help="renders without and with noise each (default 4)")
    args = ap.parse_args(argv)
    spec = overhead_camera()
    cfg = CalibrateConfig(renders_clean=args.renders, renders_noisy=args.renders)
    samples = collect_samples(scene_kinds(), spec, cfg)
    cal = fit(samples, spec)
    with open(args.out, "w") as fh:
        json.dump(cal.to_json(), fh, indent=1)
        fh.write("\n")
    for i, t in enumerate(cal.types):
        vals = " ".join(f"{f}={m:.4f}±{s:.4f}" for f, m, s in zip(FEATURES, cal.mean[i], cal.std[i], strict=True))
        print(f"{t:16s} n={cal.samples[i]:3d} {vals}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
