"""From detections to typed world positions: back-project each object's top cap and take its centre.

The top cap of an upright object (flat top of a cube or prism, crown of a revolved piece) lies right
above the centre of its base, so its back-projected centroid gives the base centre on the table without
a perspective bias, whatever the object's height or distance from the image centre.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from arrange.perception.detect import Detection, Detections
from arrange.sim.camera_model import CameraSpec, backproject


class PerceptionError(RuntimeError):
    """Perception cannot give what a plan needs (unknown objects, missing or surplus types)."""


@dataclass(frozen=True)
class Piece:
    """A classified object: its type, the centre of its base on the support (world xy, m) and support z."""

    type: str
    xy: tuple[float, float]
    z: float
    height: float
    confidence: float
    pixel: tuple[float, float]
    occluded: bool = False  # touches something too tall to be an object (e.g. the arm)


@dataclass(frozen=True)
class UnknownObject:
    """A blob that could not be classified with confidence (or is only partly visible), never guessed."""

    xy: tuple[float, float]
    z: float
    height: float
    pixel: tuple[float, float]
    reason: str
    best_guess: str
    confidence: float
    partial: bool = False


@dataclass(frozen=True)
class Pieces:
    """Everything perception found in one frame: classified pieces and unknown objects."""

    pieces: tuple[Piece, ...]
    unknown: tuple[UnknownObject, ...] = ()

    def __len__(self) -> int:
        return len(self.pieces)

    def counts(self) -> Counter[str]:
        return Counter(p.type for p in self.pieces)

    def require_known(self) -> Pieces:
        """Self if every object is classified and fully visible; otherwise PerceptionError listing the others."""
        if self.unknown:
            lines = [f"unknown object at ({u.xy[0]:.3f}, {u.xy[1]:.3f}) m, pixel ({u.pixel[0]:.0f}, {u.pixel[1]:.0f}):"
                     f" {u.reason} (nearest type {u.best_guess})" for u in self.unknown]
            raise PerceptionError("cannot plan from this frame: " + "; ".join(lines))
        return self


def object_centre(det: Detection, camera: CameraSpec) -> np.ndarray:
    """World xyz of the top-cap centroid of one detection (pixels + depth through the camera model)."""
    pts = backproject(det.cap_uv.astype(np.float64), det.cap_depth.astype(np.float64), camera)
    return pts.mean(axis=0)


def locate(detections: Detections, camera: CameraSpec) -> Pieces:
    """Typed world positions of all detections; unclassified or partly visible ones become `UnknownObject`s."""
    if tuple(detections.image_size) != (camera.width, camera.height):
        raise ValueError(f"camera: image size {camera.width}x{camera.height} does not match the detections' "
                         f"{detections.image_size[0]}x{detections.image_size[1]}")
    pieces, unknown = [], []
    for det in detections.items:
        c = object_centre(det, camera)
        xy = (float(c[0]), float(c[1]))
        cls = det.classification
        if cls.label is None or det.partial:
            reason = cls.reason or ("partly outside the image" if det.partial else "unclassified")
            if det.partial and cls.label is not None:
                reason = "partly outside the image"
            unknown.append(UnknownObject(xy, det.support_z, det.height, det.pixel, reason, cls.best,
                                         cls.confidence, det.partial))
        else:
            pieces.append(Piece(cls.label, xy, det.support_z, det.height, cls.confidence, det.pixel, det.occluded))
    return Pieces(tuple(pieces), tuple(unknown))
