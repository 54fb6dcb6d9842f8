"""Classify detected objects against calibrated references: one diagonal Gaussian per type over the features.

The references come from rendering every asset at many places in the image (`python -m
arrange.perception.calibrate`), stored in `calibration.json` beside this module; nothing at run time
comes from the simulator. A detection far from every reference, or between two, is left unclassified.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

CALIBRATION_FILE = Path(__file__).with_name("calibration.json")
CALIBRATION_FORMAT = "arrange-perception-calibration/1"
# per-feature floors of the spread, so that one very repeatable feature does not dominate
STD_FLOOR = {"top": 0.0012, "h90": 0.0015, "h50": 0.002, "radius": 0.0015, "cap_radius": 0.0015,
             "cap_elong": 0.05, "bright": 0.06, "chroma_r": 0.015, "chroma_g": 0.015}
HEAD_SUFFIX = "@head"  # a reference type of a kind standing on its head (its base up): "wr@head"
Z_CLIP = {"cap_elong": 4.0}  # view-dependent features: the largest normalised deviation counted
MAX_DISTANCE = 6.0  # normalised distance (root of the squared z-sum) beyond which a blob is unknown


class CalibrationError(RuntimeError):
    """The calibration file is missing or does not fit the detector."""


@dataclass(frozen=True)
class CentreModel:
    """How to find a type's base centre: "cap" (top-cap centroid) or "base" (circle of `radius` through the
    rim of the foot), then remove `radial` x (offset from the camera's nadir), the perspective bias.
    `reach`: the farthest the foot circle fell from the top cap's centroid in calibration (0: not measured);
    a fit farther off than that has taken something else for the foot (a compartment wall beside it)."""

    method: str = "cap"
    radial: float = 0.0
    radius: float = 0.0
    reach: float = 0.0

    def __post_init__(self) -> None:
        if self.method not in ("cap", "base"):
            raise ValueError(f"CentreModel.method: expected 'cap' or 'base', got {self.method!r}")
        if not (-0.05 <= self.radial <= 0.05):
            raise ValueError(f"CentreModel.radial: expected a small coefficient (|c| <= 0.05), got {self.radial!r}")
        if not (0.0 <= self.reach < 0.05):
            raise ValueError(f"CentreModel.reach: expected 0 <= reach < 0.05 m, got {self.reach!r}")


@dataclass(frozen=True)
class Calibration:
    """Per-type mean and spread of each feature, with the features' names and the camera it was made with."""

    types: tuple[str, ...]
    features: tuple[str, ...]
    mean: np.ndarray = field(repr=False)  # types x features
    std: np.ndarray = field(repr=False)
    samples: tuple[int, ...] = ()
    camera: dict = field(default_factory=dict, repr=False)
    centres: tuple[CentreModel, ...] = ()

    def __post_init__(self) -> None:
        shape = (len(self.types), len(self.features))
        for name in ("mean", "std"):
            a = getattr(self, name)
            if a.shape != shape:
                raise ValueError(f"Calibration.{name}: expected shape {shape}, got {a.shape}")
        if np.any(self.std <= 0):
            raise ValueError("Calibration.std: every spread must be positive")
        if self.centres and len(self.centres) != len(self.types):
            raise ValueError(f"Calibration.centres: expected {len(self.types)} models, got {len(self.centres)}")

    def centre_model(self, label: str) -> CentreModel | None:
        """The centre model of a type (None if the calibration has none)."""
        if not self.centres or label not in self.types:
            return None
        return self.centres[self.types.index(label)]

    def to_json(self) -> dict:
        return {"format": CALIBRATION_FORMAT, "features": list(self.features), "camera": self.camera,
                "types": {t: {"mean": [round(float(x), 6) for x in self.mean[i]],
                              "std": [round(float(x), 6) for x in self.std[i]],
                              "samples": int(self.samples[i]) if self.samples else 0,
                              **({"centre": {"method": self.centres[i].method,
                                             "radial": round(self.centres[i].radial, 7),
                                             "radius": round(self.centres[i].radius, 6),
                                             "reach": round(self.centres[i].reach, 6)}} if self.centres else {})}
                          for i, t in enumerate(self.types)}}

    @classmethod
    def from_json(cls, data: dict) -> Calibration:
        if data.get("format") != CALIBRATION_FORMAT:
            raise CalibrationError(f"format: expected {CALIBRATION_FORMAT!r}, got {data.get('format')!r}")
        types = tuple(data["types"])
        return cls(types=types, features=tuple(data["features"]),
                   mean=np.array([data["types"][t]["mean"] for t in types], float),
                   std=np.array([data["types"][t]["std"] for t in types], float),
                   samples=tuple(int(data["types"][t].get("samples", 0)) for t in types),
                   camera=dict(data.get("camera", {})),
                   centres=tuple(CentreModel(**data["types"][t]["centre"]) for t in types)
                   if all("centre" in data["types"][t] for t in types) else ())


@lru_cache(maxsize=4)
def _load(path: str) -> Calibration:
    p = Path(path)
    if not p.exists():
        raise CalibrationError(f"calibration file not found: {p} (run `python -m arrange.perception.calibrate`)")
    return Calibration.from_json(json.loads(p.read_text()))


def load_calibration(path: str | Path | None = None) -> Calibration:
    """The calibration stored beside this module (or at `path`)."""
    return _load(str(path or CALIBRATION_FILE))


@dataclass(frozen=True)
class Classification:
    """The class of a detection: `label` None when unknown; `best` is the nearest type even then."""

    label: str | None
    confidence: float
    best: str
    distance: float
    reason: str = ""
    upside_down: bool = False  # it matches `best` standing on its head (with confidence)


def upside_down(t: str) -> str:
    """The reference type of kind `t` standing on its head."""
    return t + HEAD_SUFFIX


def _allowed(cal: Calibration, classes: tuple[str, ...] | None) -> list[int]:
    """The calibrated types to compare with: `classes` (all when None) and their references on their head."""
    idx = list(range(len(cal.types))) if classes is None else [cal.types.index(c) for c in classes
                                                               if c in cal.types]
    if not idx:
        raise CalibrationError(f"classes: none of {classes!r} is calibrated (have {cal.types})")
    if classes is not None:
        idx += [cal.types.index(upside_down(c)) for c in classes if upside_down(c) in cal.types]
    return idx


def classify_many(features: np.ndarray, cal: Calibration, classes: tuple[str, ...] | None = None,
                  min_confidence: float = 0.9, max_distance: float = MAX_DISTANCE) -> list[Classification]:
    """Nearest type by normalised distance for every row of an N x F feature matrix; confidence is the
    posterior of the best type among the allowed ones (equal priors, the calibrated Gaussians)."""
    f = np.atleast_2d(np.asarray(features, float))
    if f.shape[1] != len(cal.features):
        raise CalibrationError(f"features: expected {len(cal.features)} values, got {f.shape[1]}")
    idx = _allowed(cal, classes)
    z = (f[:, None, :] - cal.mean[idx][None]) / cal.std[idx][None]
    # the top cap's elongation depends on the view (a king's cross seen edge-on measured 6 spreads above
    # its calibrated mean): it may lower a type's distance, never rule a type out on its own
    clip = np.array([Z_CLIP.get(name, np.inf) for name in cal.features])
    z = np.clip(z, -clip, clip)
    d2 = np.sum(z * z, axis=2)  # N x classes
    order = np.argsort(d2, axis=1)
    best = order[:, 0]
    rows = np.arange(f.shape[0])
    post = 1.0 / np.sum(np.exp(-0.5 * (d2 - d2[rows, best][:, None])), axis=1)
    out = []
    for i in rows:
        dist = math.sqrt(float(d2[i, best[i]]))
        name = cal.types[idx[best[i]]]
        conf = float(post[i])
        if dist > max_distance:
            out.append(Classification(None, conf, name.removesuffix(HEAD_SUFFIX), dist,
                                      f"unlike every calibrated type (distance {dist:.1f})"))
        elif name.endswith(HEAD_SUFFIX):
            kind = name.removesuffix(HEAD_SUFFIX)
            sure = conf >= min_confidence
            out.append(Classification(None, conf, kind, dist, f"{'a' if sure else 'perhaps a'} {kind} standing on "
                                      f"its head ({conf:.2f})", upside_down=sure))
        elif conf < min_confidence:
            second = cal.types[idx[order[i, 1]]].removesuffix(HEAD_SUFFIX) if len(idx) > 1 else name
            out.append(Classification(None, conf, name, dist, f"ambiguous between {name} and {second} ({conf:.2f})"))
        else:
            out.append(Classification(name, conf, name, dist))
    return out


def classify(features: np.ndarray, cal: Calibration, classes: tuple[str, ...] | None = None,
             min_confidence: float = 0.9, max_distance: float = MAX_DISTANCE) -> Classification:
    """The class of one feature vector (see `classify_many`)."""
    return classify_many(np.asarray(features)[None, :], cal, classes, min_confidence, max_distance)[0]
