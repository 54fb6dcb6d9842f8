"""From detections to typed world positions: back-project pixels with their depth and find each base centre.

The top cap of an upright object (flat top of a cube or prism, crown of a revolved piece) lies above the
centre of its base, so its back-projected centroid is the base centre up to a small perspective bias
(the cap's near side shows more than its far side); for shapes whose top is off-centre (the knight) the
rim of the foot is fitted with a circle of the calibrated radius instead. The calibration chooses the
method per shape and measures the remaining bias, proportional to the offset from the camera's nadir.
"""

from __future__ import annotations

import numpy as np

from arrange.camera import CameraSpec, backproject, backproject_arrays
from arrange.perceived import PerceptionError, Piece, Pieces, UnknownObject
from arrange.perception.classify import Calibration, CentreModel, load_calibration
from arrange.perception.detect import Detection, Detections
from arrange.perception.lying import lying_pose

__all__ = ["PerceptionError", "Piece", "Pieces", "UnknownObject", "base_points", "fit_base_circle", "locate",
           "object_centre"]


def object_centre(det: Detection, camera: CameraSpec) -> np.ndarray:
    """World xyz of the top-cap centroid of one detection (pixels + depth through the camera model)."""
    pts = backproject(det.cap_uv.astype(np.float64), det.cap_depth.astype(np.float64), camera)
    return pts.mean(axis=0)


def base_points(det: Detection, camera: CameraSpec) -> np.ndarray:
    """World xy of the visible points of the object's foot (its lowest centimetre)."""
    if det.base_uv.shape[0] == 0:
        return np.zeros((0, 2))
    return backproject(det.base_uv.astype(np.float64), det.base_depth.astype(np.float64), camera)[:, :2]


def fit_base_circle(xy: np.ndarray, radius: float, start: np.ndarray, bins: int = 36, rounds: int = 3) -> np.ndarray:
    """Centre of a circle of known radius through the outer rim of the foot's visible points.

    Per angular bin around the current centre the outermost point is the rim; bins whose outermost point
    falls well inside the radius are hidden (behind the body) and left out. Gauss-Newton on the rim points.
    """
    c = np.asarray(start, float).copy()
    if xy.shape[0] < 8:
        return c
    for _ in range(rounds):
        rel = xy - c
        r = np.hypot(rel[:, 0], rel[:, 1])
        b = ((np.arctan2(rel[:, 1], rel[:, 0]) + np.pi) / (2 * np.pi) * bins).astype(np.int64) % bins
        best = np.full(bins, -1)
        order = np.lexsort((r, b))  # by bin, then radius: the last of each bin is its outermost point
        last = np.r_[b[order][1:] != b[order][:-1], True]
        best[b[order][last]] = order[last]
        rim = best[best >= 0]
        rim = rim[r[rim] > radius - 0.003]
        if rim.size < 6:
            return c
        pts = xy[rim]
        for _ in range(2):
            rel = pts - c
            dist = np.hypot(rel[:, 0], rel[:, 1])
            ux, uy = rel[:, 0] / dist, rel[:, 1] / dist
            a, bb, d = float(ux @ ux), float(ux @ uy), float(uy @ uy)
            det = a * d - bb * bb
            if det < 1e-3 * (a + d) ** 2:  # rim too one-sided to pin the centre down
                return c
            rx, ry = float(ux @ (dist - radius)), float(uy @ (dist - radius))
            c = c + np.array([d * rx - bb * ry, a * ry - bb * rx]) / det
    return c


def centre_model(cal: Calibration | None, label: str | None) -> CentreModel | None:
    return cal.centre_model(label) if (cal is not None and label is not None) else None


def correct_centre(raw: np.ndarray, model: CentreModel | None, camera: CameraSpec) -> np.ndarray:
    """Remove the calibrated perspective bias (proportional to the offset from the camera's nadir)."""
    if model is None:
        return raw
    return raw - model.radial * (raw - np.asarray(camera.eye[:2], float))


def centre_xy(det: Detection, camera: CameraSpec, cal: Calibration | None, label: str | None,
              cap: np.ndarray | None = None) -> np.ndarray:
    """The base centre of one detection: top-cap centroid or foot-circle fit, as calibrated for its type,
    less the calibrated perspective bias along the line from the camera's nadir."""
    cap = object_centre(det, camera)[:2] if cap is None else cap
    model = centre_model(cal, label)
    raw = cap
    if model is not None and model.method == "base" and model.radius > 0:
        raw = fit_base_circle(base_points(det, camera), model.radius, cap)
        if model.reach > 0 and float(np.hypot(*(raw - cap))) > model.reach:
            raw = cap  # the rim fit went farther than calibration ever saw: it caught a wall or a neighbour
    return correct_centre(raw, model, camera)


def _cap_centroids(dets: tuple[Detection, ...], camera: CameraSpec) -> np.ndarray:
    """Top-cap centroids (world xy) of all detections with one back-projection call."""
    if not dets:
        return np.zeros((0, 2))
    n = np.array([len(d.cap_depth) for d in dets])
    uv = np.concatenate([d.cap_uv for d in dets]).astype(np.float64)
    dep = np.concatenate([d.cap_depth for d in dets]).astype(np.float64)
    pts = backproject_arrays(uv[:, 0], uv[:, 1], dep, camera.intrinsics(), camera.pose())[:, :2]
    starts = np.r_[0, np.cumsum(n)[:-1]]
    return np.add.reduceat(pts, starts, axis=0) / np.maximum(n, 1)[:, None]


def locate(detections: Detections, camera: CameraSpec, calibration: Calibration | None = None) -> Pieces:
    """Typed world positions of all detections; unclassified or partly visible ones become `UnknownObject`s.

    The per-type centre models come from the calibration (the stored one by default).
    """
    cal = calibration if calibration is not None else load_calibration()
    if tuple(detections.image_size) != (camera.width, camera.height):
        raise ValueError(f"camera: image size {camera.width}x{camera.height} does not match the detections' "
                         f"{detections.image_size[0]}x{detections.image_size[1]}")
    pieces, unknown = [], []
    caps = _cap_centroids(detections.items, camera)
    for det, cap in zip(detections.items, caps, strict=True):
        cls = det.classification
        c = centre_xy(det, camera, cal, cls.label, cap)
        xy = (float(c[0]), float(c[1]))
        if cls.label is None or det.partial:
            reason = "partly outside the image" if det.partial else (cls.reason or "unclassified")
            lying = None if det.partial or det.occluded else lying_pose(det.points)
            unknown.append(UnknownObject(xy, det.support_z, det.height, det.pixel, reason, cls.best,
                                         cls.confidence, det.partial, lying,
                                         cls.upside_down and not (det.partial or det.occluded)))
        else:
            pieces.append(Piece(cls.label, xy, det.support_z, det.height, cls.confidence, det.pixel, det.occluded,
                                det.top_tilt))
    return Pieces(tuple(pieces), tuple(unknown))
