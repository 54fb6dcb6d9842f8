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
from dataclasses import dataclass, replace

import numpy as np

from arrange.camera import CameraSpec, Frame
from arrange.perception.classify import CALIBRATION_FILE, STD_FLOOR, Calibration, CentreModel, upside_down
from arrange.perception.detect import FEATURES, Detection, DetectParams, detect
from arrange.perception.locate import base_points, fit_base_circle, object_centre
from arrange.scenes.rig import overhead_camera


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
                   noisy: bool, rng: np.random.Generator, heads: Sequence[float] = ()) -> Frame:
    """Build a world with the table and the given objects, render it once. `heads`: per object its height when
    it stands on its head (turned over, its base up), 0 when it stands on its base."""
    from arrange.sim.camera import CameraNoise, render
    from arrange.sim.world import World

    with World() as w:
        w.add_table()
        for k, (path, (x, y), a) in enumerate(zip(urdfs, xy, yaw, strict=True)):
            h = heads[k] if heads else 0.0
            c, s = math.cos(a / 2), math.sin(a / 2)
            # a half turn about x after the yaw: the quaternion (x, y, z, w) of Rz(a) Rx(pi)
            orn = (c, s, 0.0, 0.0) if h > 0 else (0.0, 0.0, s, c)
            w.load_urdf(path, (float(x), float(y), h), orn)
        if heads:
            w.step(60)  # a piece on its head settles onto its crown
        return render(w, spec, CameraNoise.typical() if noisy else None, rng if noisy else None)


@dataclass(frozen=True)
class Sample:
    """One calibration detection: the type that stands there by construction, its true base centre."""

    type: str
    xy: tuple[float, float]
    detection: Detection
    noisy: bool = False


def collect_samples(kinds: Mapping[str, str], spec: CameraSpec, cfg: CalibrateConfig,
                    heads: Mapping[str, float] | None = None) -> list[Sample]:
    """Detections of the calibration renders, each matched to the layout it was rendered from; the types in
    `heads` stand on their head (the value: their height)."""
    rng = np.random.default_rng(cfg.seed)
    grid = grid_positions(cfg)
    types = list(kinds)
    # a broad placeholder calibration so that detection runs; only the features are used here
    bootstrap = Calibration(types=("any",), features=FEATURES, mean=np.zeros((1, len(FEATURES))),
                            std=np.ones((1, len(FEATURES))) * 1e3)
    params = DetectParams(calibration=bootstrap)
    out = []
    for r in range(cfg.renders_clean + cfg.renders_noisy):
        reps = math.ceil(len(grid) / len(types))
        assign = rng.permutation(np.tile(np.arange(len(types)), reps))[: len(grid)]
        xy = grid + rng.uniform(-cfg.jitter, cfg.jitter, grid.shape)
        yaw = rng.uniform(-math.pi, math.pi, len(grid))
        frame = _render_layout([kinds[types[a]] for a in assign], xy, yaw, spec, r >= cfg.renders_clean, rng,
                               [heads[types[a]] for a in assign] if heads else ())
        for det in detect(frame, params).items:
            c = object_centre(det, spec)[:2]
            k = int(np.argmin(np.linalg.norm(xy - c, axis=1)))
            if np.linalg.norm(xy[k] - c) < 0.01 and not det.partial:
                out.append(Sample(types[assign[k]], (float(xy[k, 0]), float(xy[k, 1])), det, r >= cfg.renders_clean))
    return out


def _rim_radius(samples: list[Sample], spec: CameraSpec) -> float:
    """Radius of a type's foot: the median outermost distance of foot points from the true centre."""
    radii = []
    for s in samples:
        pts = base_points(s.detection, spec)
        if pts.shape[0] >= 8:
            radii.append(float(np.percentile(np.linalg.norm(pts - np.asarray(s.xy), axis=1), 98)))
    return float(np.median(radii)) if radii else 0.0


def fit_centre(samples: list[Sample], spec: CameraSpec) -> tuple[CentreModel, float]:
    """The centre model (method and radial bias) with the smallest largest error; returns it and that error."""
    nadir = np.asarray(spec.eye[:2], float)
    truth = np.array([s.xy for s in samples])
    radius = _rim_radius(samples, spec)
    cands = {"cap": np.array([object_centre(s.detection, spec)[:2] for s in samples])}
    if radius > 0:
        cands["base"] = np.array([fit_base_circle(base_points(s.detection, spec), radius, c)
                                  for s, c in zip(samples, cands["cap"], strict=True)])
    best: tuple[CentreModel, float] | None = None
    for method, raw in cands.items():
        off = raw - nadir
        err = raw - truth
        coef = float(np.sum(err * off) / max(1e-12, np.sum(off * off)))  # least squares: err ~ coef * off
        resid = np.linalg.norm(err - coef * off, axis=1)
        score = float(np.percentile(resid, 98))
        # the foot-circle fit costs more time: take it only where it is clearly better (the knight)
        if best is None or score < (0.7 if method == "base" else 1.0) * best[1]:
            reach = float(np.linalg.norm(raw - cands["cap"], axis=1).max()) if method == "base" else 0.0
            best = (CentreModel(method, float(np.clip(coef, -0.05, 0.05)), radius, reach), score)
    assert best is not None
    return best


def fit(samples: list[Sample], spec: CameraSpec, types: Sequence[str],
        shapes: Mapping[str, str] | None = None, verbose: bool = True) -> Calibration:
    """Mean and spread (with floors) of each feature per type, and a centre model per shape.

    `shapes` maps a type to its shape (e.g. "wq" and "bq" share the queen's); the centre models are fitted
    on the noise-free renders of all types of a shape.
    """
    shapes = dict(shapes or {t: t for t in types})
    floor = np.array([STD_FLOOR[f] for f in FEATURES])
    models: dict[str, CentreModel] = {}
    for shape in sorted(set(shapes.values())):
        mine = [s for s in samples if shapes[s.type] == shape and not s.noisy]
        if len(mine) < 5:
            raise RuntimeError(f"calibration: only {len(mine)} noise-free samples of shape {shape!r}")
        model, err = fit_centre(mine, spec)
        models[shape] = model
        if verbose:
            print(f"{shape:16s} centre by {model.method}: radial bias {model.radial:+.5f}, "
                  f"98th pct error {err * 1000:.2f} mm (noise off)")
    means, stds, counts, centres = [], [], [], []
    for t in types:
        mine = [s for s in samples if s.type == t]
        if len(mine) < 5:
            raise RuntimeError(f"calibration: only {len(mine)} samples of {t!r}; is the asset visible?")
        f = np.array([s.detection.features for s in mine])
        means.append(f.mean(axis=0))
        stds.append(np.maximum(f.std(axis=0), floor))
        counts.append(len(mine))
        centres.append(models[shapes[t]])
    cam = {"width": spec.width, "height": spec.height, "fov_deg": spec.fov_deg, "eye": list(spec.eye),
           "target": list(spec.target)}
    return Calibration(tuple(types), FEATURES, np.array(means), np.array(stds), tuple(counts), cam, tuple(centres))


def scene_kinds() -> tuple[dict[str, str], dict[str, str]]:
    """Every type of every scene with its asset (the 12 chess pieces and the packing classes), and its shape."""
    from arrange.scenes.kinds import CHESS_KINDS, PACK_KINDS

    urdfs = {t: k.urdf for t, k in {**CHESS_KINDS, **PACK_KINDS}.items()}
    shapes = {t: (t[1:] if t in CHESS_KINDS else t) for t in urdfs}
    return urdfs, shapes


def head_kinds() -> tuple[dict[str, str], dict[str, float]]:
    """The reference of every kind that stands one way only (a chess piece) standing on its head: its type name
    (see `classify.upside_down`), asset and height. Kinds alike on both ends need none."""
    from arrange.scenes.kinds import CHESS_KINDS, PACK_KINDS

    kinds = {t: k for t, k in {**CHESS_KINDS, **PACK_KINDS}.items() if len(k.rest_axes) == 1}
    return ({upside_down(t): k.urdf for t, k in kinds.items()}, {upside_down(t): k.height for t, k in kinds.items()})


def calibrate(spec: CameraSpec, cfg: CalibrateConfig) -> Calibration:
    """References of every kind standing (the renders of `cfg`), then of those that stand one way only on their
    head (renders of their own, seeded one further)."""
    kinds, shapes = scene_kinds()
    cal = fit(collect_samples(kinds, spec, cfg), spec, list(kinds), shapes)
    heads, heights = head_kinds()
    on_head = fit(collect_samples(heads, spec, replace(cfg, seed=cfg.seed + 1), heights), spec, list(heads))
    return merged(cal, on_head)


def merged(a: Calibration, b: Calibration) -> Calibration:
    """One calibration holding the types of `a`, then those of `b` (the same features and camera)."""
    if a.features != b.features:
        raise ValueError(f"features: {a.features} against {b.features}")
    return Calibration(a.types + b.types, a.features, np.vstack([a.mean, b.mean]), np.vstack([a.std, b.std]),
                       a.samples + b.samples, a.camera, a.centres + b.centres)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m arrange.perception.calibrate", description=__doc__)
    ap.add_argument("--out", default=str(CALIBRATION_FILE), help="where to write the calibration JSON")
    ap.add_argument("--renders", type=int, default=4, help="renders without and with noise each (default 4)")
    ap.add_argument("--width", type=int, default=None, help="overhead camera width in pixels (default: its default)")
    ap.add_argument("--height", type=int, default=None, help="overhead camera height in pixels")
    args = ap.parse_args(argv)
    default = overhead_camera()
    spec = overhead_camera(args.width or default.width, args.height or default.height)
    cal = calibrate(spec, CalibrateConfig(renders_clean=args.renders, renders_noisy=args.renders))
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
