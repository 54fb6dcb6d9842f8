"""Find objects in an RGB-D frame: height above the background surfaces, top-view clustering, features, class.

Steps: median-filtered metric depth -> world height map; the background surface (table, board, tray floor,
belt) is the grey opening of the height map with a window wider than any object, so anything narrow and
high is an object ("core"; lower pixels next to a core are its foot); object pixels are back-projected
and binned into an orthographic top-view grid, where leaning (perspective) silhouettes collapse onto their
footprints; touching cores are split there at the neck between distance-transform peaks; each object gets
features (height percentiles, footprint, top-cap size and elongation, colour relative to the table) and a
class from the calibrated references (`classify`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np

from arrange.camera import CameraSpec, Frame, backproject_arrays, project
from arrange.perception.classify import Calibration, Classification, classify_many, load_calibration

FEATURES = ("top", "h90", "h50", "radius", "cap_radius", "cap_elong", "bright", "chroma_r", "chroma_g")


@dataclass(frozen=True)
class DetectParams:
    """Thresholds of the detector (metres unless noted) and the classes the scene can contain."""

    min_height: float = 0.018  # an object core rises this high above its support (board, walls: 1 cm)
    edge_height: float = 0.004  # lower pixels next to a core still belong to the object's footprint
    footprint_reach: float = 0.012  # how far a footprint extends sideways beyond its core (image)
    foot_reach: float = 0.007  # the same in the top view, where perspective no longer widens it
    occluder_z: float = 0.15  # anything above this world height is not an object (the arm)
    # opening window: wider than any object's top view (at most 3.3 cm across), narrower than a lone tray
    # compartment (5 cm outside its walls), so that the floor of a compartment at the tray's edge or beside
    # the belt frame is found as its own surface instead of the table next to it
    background_size: float = 0.042
    cell: float = 0.002  # top-view grid cell
    split_depth: float = 0.005  # watershed markers: top-view points at least this far inside the footprint
    split_ratio: float = 0.75  # ... and at least this fraction of the deepest point within `split_window`
    split_window: float = 0.04
    split_extent: float = 0.045  # only top-view components wider than this can hold several objects
    min_area: float = 2.0e-4  # smaller blobs are noise (m^2 of footprint)
    cap_depth: float = 0.006  # the top cap: points within this of the object's top
    base_band: float = 0.011  # points below this height belong to a piece's foot (chess bases are 8-9 mm)
    base_clearance: float = 0.16  # points this close to the arm's base axis (world origin) belong to the arm
    classes: tuple[str, ...] | None = None  # restrict classification to these types (None: all calibrated)
    min_confidence: float = 0.9
    calibration: Calibration | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name in ("min_height", "edge_height", "footprint_reach", "background_size", "cell", "split_depth",
                     "min_area", "cap_depth"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and v > 0):
                raise ValueError(f"{name}: expected a positive number, got {v!r}")
        if self.edge_height >= self.min_height:
            raise ValueError(f"edge_height: expected below min_height ({self.min_height}), got {self.edge_height!r}")
        if not (0.0 <= self.min_confidence <= 1.0):
            raise ValueError(f"min_confidence: expected 0..1, got {self.min_confidence!r}")


@dataclass(frozen=True)
class Detection:
    """One object seen in the frame (pixel-domain facts plus its features and class).

    `cap_uv` / `cap_depth`: pixels of its top cap and their depths (what `locate` back-projects);
    `base_uv` / `base_depth`: the same for its foot (the lowest centimetre);
    `support_z`: the surface it stands on; `partial`: it touches the image border (only partly visible);
    `occluded`: it touches something too tall to be an object (the arm).
    """

    pixel: tuple[float, float]
    n_pixels: int
    cap_uv: np.ndarray = field(repr=False)
    cap_depth: np.ndarray = field(repr=False)
    base_uv: np.ndarray = field(repr=False)
    base_depth: np.ndarray = field(repr=False)
    support_z: float
    height: float
    footprint_area: float
    features: np.ndarray = field(repr=False)
    color: tuple[float, float, float]
    classification: Classification
    partial: bool = False
    occluded: bool = False
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)  # world x, y, height above
    # the support of every point (what tells an object lying on its side, see `perception.lying`)
    top_tilt: float = 0.0  # rad: the slope of the plane through its highest points (a flat top leaning with it)

    @property
    def label(self) -> str | None:
        return self.classification.label

    @property
    def confidence(self) -> float:
        return self.classification.confidence


@dataclass(frozen=True)
class Detections:
    """All objects of one frame, and the frame size and table brightness they were measured against."""

    items: tuple[Detection, ...]
    image_size: tuple[int, int]  # (width, height)
    table_brightness: float

    def __len__(self) -> int:
        return len(self.items)


@lru_cache(maxsize=8)
def _ray_z(spec: CameraSpec) -> np.ndarray:
    """Per-pixel world z-component of the unit-depth viewing ray (H x W float32) of a camera."""
    k = spec.intrinsics()
    r = spec.pose()[:3, :3]
    vv, uu = np.mgrid[0 : spec.height, 0 : spec.width].astype(np.float32)
    return (r[2, 0] * (uu - k[0, 2]) / k[0, 0] + r[2, 1] * (vv - k[1, 2]) / k[1, 1] + r[2, 2]).astype(np.float32)


def _pixel_size(spec: CameraSpec) -> float:
    """Size of a pixel on the table (m), at the distance of the optical axis' hit point."""
    eye = np.asarray(spec.eye, float)
    return float(eye[2] / max(1e-6, -spec.pose()[2, 2])) / spec.focal


def height_map(frame: Frame, depth: np.ndarray | None = None) -> np.ndarray:
    """World z of every pixel (H x W float32), from the frame's depth or the given (filtered) depth."""
    rz = _ray_z(frame.spec)
    return (np.float32(frame.pose[2, 3]) + (frame.depth if depth is None else depth) * rz).astype(np.float32)


def background_surface(hmap: np.ndarray, window_px: float, shrink: int = 1) -> np.ndarray:
    """Grey opening of the height map: the surfaces wider than the window (table, board, tray floor, belt).

    With `shrink` > 1 it is computed on a smaller, area-averaged copy and scaled back up (faster on large
    frames). The frames here are read at full size: averaging merges the narrow strip of floor left beside
    an object pushed against a wall with the wall's top, and the floor of a full compartment reads
    millimetres high. The kernel is the odd size nearest to the window (a coarser rounding could make it
    wider than the narrowest surface it must keep).
    """
    if shrink < 1:
        raise ValueError(f"shrink: expected a positive integer, got {shrink!r}")
    h, w = hmap.shape
    small = cv2.resize(hmap, (max(1, w // shrink), max(1, h // shrink)), interpolation=cv2.INTER_AREA)
    k = max(3, 2 * int(round((window_px / shrink - 1) / 2)) + 1)
    opened = cv2.morphologyEx(small, cv2.MORPH_OPEN, cv2.getStructuringElement(cv2.MORPH_RECT, (k, k)))
    return cv2.resize(opened, (w, h), interpolation=cv2.INTER_LINEAR)


def foreground(frame: Frame, p: DetectParams) -> tuple[np.ndarray, ...]:
    """Object pixels, the support surface under every pixel, the occluder, table and object-core masks,
    and the median-filtered depth that all measurements use."""
    px = _pixel_size(frame.spec)
    depth = cv2.medianBlur(np.ascontiguousarray(frame.depth, dtype=np.float32), 3)  # per-pixel noise, edges kept
    hmap = height_map(frame, depth)
    support = background_surface(hmap, p.background_size / px)
    rel = hmap - support
    occ = hmap > p.occluder_z
    core = (rel > p.min_height) & ~occ
    reach = max(1, int(round(p.footprint_reach / px)))
    near_core = cv2.dilate(core.view(np.uint8), cv2.getStructuringElement(cv2.MORPH_RECT, (2 * reach + 1,) * 2))
    fg = (rel > p.edge_height) & (near_core > 0) & ~occ
    table = ~near_core.astype(bool) & ~occ & (np.abs(rel) < 0.002)
    return fg, support, occ, table, core, depth


def detect(frame: Frame, params: DetectParams | None = None) -> Detections:
    """Detect, split, measure and classify every object in the frame (no simulator data used)."""
    p = params or DetectParams()
    cal = p.calibration if p.calibration is not None else load_calibration()
    spec = frame.spec
    h, w = spec.height, spec.width
    fg, support, occ, table, core, depth = foreground(frame, p)
    tb = frame.rgb[::4, ::4][table[::4, ::4]]
    table_b = float(np.median(tb.sum(axis=1, dtype=np.float32))) if tb.size else 1.0

    vv, uu = np.divmod(np.flatnonzero(fg), w)
    if vv.size == 0:
        return Detections((), (w, h), table_b)
    d = depth[vv, uu].astype(np.float64)
    pts = backproject_arrays(uu.astype(np.float64), vv.astype(np.float64), d, frame.K, frame.pose)
    off_arm = np.hypot(pts[:, 0], pts[:, 1]) > p.base_clearance
    if not off_arm.all():
        uu, vv, d, pts = uu[off_arm], vv[off_arm], d[off_arm], pts[off_arm]
        if uu.size == 0:
            return Detections((), (w, h), table_b)
    # top-view grid over the points' bounding box
    ix = np.floor(pts[:, 0] / p.cell).astype(np.int64)
    iy = np.floor(pts[:, 1] / p.cell).astype(np.int64)
    cx, cy = ix - ix.min() + 3, iy - iy.min() + 3
    shape = (int(cx.max()) + 4, int(cy.max()) + 4)
    # objects are the cores (points high above their support) in the top view, split where they touch;
    # lower points (feet, sides) join the core they lie next to, so they never bridge two objects
    is_core = core[vv, uu]
    cores0 = np.zeros(shape, np.uint8)
    cores0[cx[is_core], cy[is_core]] = 1
    cores = cv2.morphologyEx(cores0, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    core_lab = _split(cores, p)
    n_labels = int(core_lab.max()) + 1
    if n_labels > 65535:
        raise ValueError(f"too many blobs in the frame ({n_labels}); is the depth image valid?")
    r = max(1, int(round(p.foot_reach / p.cell)))
    grown = cv2.dilate(core_lab.astype(np.uint16), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1,) * 2))
    lab_grid = np.where(core_lab > 0, core_lab, grown.astype(core_lab.dtype))
    lab = lab_grid[cx, cy]
    seen0 = np.zeros(shape, np.uint8)
    seen0[cx, cy] = 1
    seen = cv2.morphologyEx(seen0, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    cell_counts = np.bincount(lab_grid[(seen > 0) | (cores > 0)], minlength=n_labels)
    # keep the points of components big enough to be objects, sorted by component, then by height
    area = cell_counts * (p.cell * p.cell)
    npts = np.bincount(lab, minlength=n_labels)
    good = (area >= p.min_area) & (npts >= 8)
    good[0] = False
    keep = good[lab]
    if not keep.any():
        return Detections((), (w, h), table_b)
    lab, uu, vv, d, pts = lab[keep], uu[keep], vv[keep], d[keep], pts[keep]
    ix, iy = cx[keep], cy[keep]  # non-negative top-view cell indices
    order = np.lexsort((pts[:, 2], lab))
    lab, uu, vv, d, pts, ix, iy = lab[order], uu[order], vv[order], d[order], pts[order], ix[order], iy[order]
    ids, starts, counts = np.unique(lab, return_index=True, return_counts=True)
    ends = starts + counts
    dense = np.repeat(np.arange(ids.size), counts)  # 0..n-1 object index of every point
    m = _measure_all(frame, p, support, occ, table_b, ids, starts, ends, counts, dense, uu, vv, d, pts, ix, iy,
                     area[ids])
    cls = classify_many(m["features"], cal, p.classes, p.min_confidence)
    items = []
    for k in range(ids.size):
        if m["top"][k] < p.min_height:
            continue
        sl = slice(starts[k], ends[k])
        cap, base = m["cap"][sl], m["base"][sl]
        u, v, ds = uu[sl], vv[sl], d[sl]
        f = m["features"][k]
        items.append(Detection(
            pixel=(float(m["pixel"][k, 0]), float(m["pixel"][k, 1])), n_pixels=int(counts[k]),
            cap_uv=np.column_stack([u[cap], v[cap]]).astype(np.float32), cap_depth=ds[cap].astype(np.float32),
            base_uv=np.column_stack([u[base], v[base]]).astype(np.float32), base_depth=ds[base].astype(np.float32),
            support_z=float(m["support"][k]), height=float(m["top"][k]), footprint_area=float(area[ids[k]]),
            features=f, color=(float(m["color"][k, 0]), float(m["color"][k, 1]), float(m["color"][k, 2])),
            classification=cls[k],
            partial=bool(m["partial"][k]), occluded=bool(m["occluded"][k]),
            points=np.column_stack([pts[sl, :2], pts[sl, 2] - m["support"][k]]),
            top_tilt=_top_tilt(pts[sl], float(m["support"][k] + m["top"][k])),
        ))
    items.sort(key=lambda t: (t.pixel[1], t.pixel[0]))
    return Detections(tuple(items), (w, h), table_b)


def _measure_all(frame, p, support, occ, table_b, ids, starts, ends, counts, dense, uu, vv, d, pts, ix, iy,
                 areas):  # type: ignore[no-untyped-def]
    """Features of every component at once; points arrive sorted by component, then by height."""
    n = ids.size
    w, h = frame.spec.width, frame.spec.height
    z = pts[:, 2]
    # the top: mean of the three highest points (robust to a single noisy pixel)
    top_i = np.maximum(ends - 3, starts)
    csum = np.r_[0.0, np.cumsum(z)]
    top_z = (csum[ends] - csum[top_i]) / (ends - top_i)
    # support: the background surface under the object, read where its top point's column meets the table
    txy = pts[ends - 1, :2]
    ground = np.column_stack([txy, np.zeros(n)])
    uvg = project(ground, frame.spec).uv
    gu = np.clip(np.round(uvg[:, 0]).astype(np.int64), 0, w - 1)
    gv = np.clip(np.round(uvg[:, 1]).astype(np.int64), 0, h - 1)
    sz = support[gv, gu].astype(np.float64)
    top = top_z - sz
    hz = z - sz[dense]
    h90 = hz[starts + ((counts - 1) * 0.9).astype(np.int64)]
    h50 = hz[starts + ((counts - 1) * 0.5).astype(np.int64)]
    cap = hz > (top - p.cap_depth)[dense]
    key = dense[cap] * (1 << 40) + ix[cap] * (1 << 20) + iy[cap]
    cap_cells = np.bincount(np.unique(key) >> 40, minlength=n)
    radius = np.sqrt(areas / math.pi)
    cap_radius = np.sqrt(cap_cells * p.cell * p.cell / math.pi)
    upper = hz > (0.5 * top)[dense]
    rgb = frame.rgb[vv[upper], uu[upper]].astype(np.float64)
    nu = np.maximum(np.bincount(dense[upper], minlength=n), 1)
    col = np.column_stack([np.bincount(dense[upper], weights=rgb[:, c], minlength=n) for c in range(3)]) / nu[:, None]
    ssum = col.sum(axis=1) + 1e-6
    elong = _elongation(pts[cap, :2], dense[cap], n)  # the knight's head top is long, other tops round
    feats = np.column_stack([top, h90, h50, radius, cap_radius, elong, ssum / table_b, col[:, 0] / ssum,
                             col[:, 1] / ssum])
    umin, umax = np.minimum.reduceat(uu, starts), np.maximum.reduceat(uu, starts)
    vmin, vmax = np.minimum.reduceat(vv, starts), np.maximum.reduceat(vv, starts)
    partial = (umin <= 0) | (vmin <= 0) | (umax >= w - 1) | (vmax >= h - 1)
    if occ.any():
        occ_near = cv2.dilate(occ.view(np.uint8), np.ones((7, 7), np.uint8))
        occluded = np.bincount(dense, weights=occ_near[vv, uu], minlength=n) > 0
    else:
        occluded = np.zeros(n, bool)
    base = (hz > p.edge_height) & (hz < p.base_band)
    pixel = np.column_stack([np.bincount(dense, weights=uu, minlength=n), np.bincount(dense, weights=vv, minlength=n)])
    return {"features": feats, "top": top, "support": sz, "cap": cap, "base": base, "color": col / 255.0,
            "partial": partial, "occluded": occluded, "pixel": pixel / counts[:, None]}


TILT_BAND = 0.003  # m: the points this close to an object's top make the plane whose slope is its top's tilt
TILT_MIN_POINTS = 20


def _top_tilt(pts: np.ndarray, top_z: float) -> float:
    """The angle (rad) between the least-squares plane through an object's points within TILT_BAND of its top
    and the horizontal; 0 with too few such points. A flat top standing upright reads under 2 degrees."""
    sel = pts[pts[:, 2] > top_z - TILT_BAND]
    if len(sel) < TILT_MIN_POINTS:
        return 0.0
    a = np.column_stack([sel[:, 0] - sel[:, 0].mean(), sel[:, 1] - sel[:, 1].mean()])
    coef, *_ = np.linalg.lstsq(a, sel[:, 2] - sel[:, 2].mean(), rcond=None)
    return float(math.atan(math.hypot(float(coef[0]), float(coef[1]))))


def _elongation(xy: np.ndarray, group: np.ndarray, n: int) -> np.ndarray:
    """Per group, sqrt of the ratio of the principal variances of the points' xy (1 for a round top view)."""
    cnt = np.maximum(np.bincount(group, minlength=n), 1)
    mx = np.bincount(group, weights=xy[:, 0], minlength=n) / cnt
    my = np.bincount(group, weights=xy[:, 1], minlength=n) / cnt
    dx, dy = xy[:, 0] - mx[group], xy[:, 1] - my[group]
    sxx = np.bincount(group, weights=dx * dx, minlength=n) / cnt
    syy = np.bincount(group, weights=dy * dy, minlength=n) / cnt
    sxy = np.bincount(group, weights=dx * dy, minlength=n) / cnt
    tr, det = sxx + syy, sxx * syy - sxy * sxy
    disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
    lo, hi = tr / 2 - disc, tr / 2 + disc
    return np.sqrt(hi / np.maximum(lo, 1e-12))


def _split(mask: np.ndarray, p: DetectParams) -> np.ndarray:
    """Label the top-view mask, splitting touching footprints at the necks between distance-transform peaks.

    Only components wider than one object (`split_extent`) are examined, each in its own crop.
    """
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    ext = p.split_extent / p.cell
    big = np.nonzero((stats[1:, cv2.CC_STAT_WIDTH] > ext) | (stats[1:, cv2.CC_STAT_HEIGHT] > ext))[0] + 1
    out = labels
    nxt = n
    win = max(3, int(round(p.split_window / p.cell)) | 1)
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (win, win))
    for c in big:
        x, y, bw, bh = (int(v) for v in stats[c, :4])
        sl = (slice(max(0, y - 1), y + bh + 1), slice(max(0, x - 1), x + bw + 1))
        region = labels[sl] == c
        sub = region.astype(np.uint8)
        dist = cv2.distanceTransform(sub, cv2.DIST_L2, 3)
        # markers: cells near the top of their local distance peak (within a window about one object wide),
        # so that two touching footprints get one marker each even when the neck between them is thick
        local_max = cv2.dilate(dist, kernel)
        peaks = (dist > p.split_depth / p.cell) & (dist >= p.split_ratio * local_max)
        nm, markers = cv2.connectedComponents(peaks.astype(np.uint8), connectivity=8)
        if nm < 3:
            continue
        # every cell goes to its nearest marker (a Voronoi split along the neck)
        inside = markers > 0
        _, near = cv2.distanceTransformWithLabels((~inside).astype(np.uint8), cv2.DIST_L2, 3,
                                                  labelType=cv2.DIST_LABEL_CCOMP)
        to_marker = np.zeros(int(near.max()) + 1, np.int64)
        to_marker[near[inside]] = markers[inside]
        nearest = to_marker[near]
        if out is labels:
            out = labels.copy()
        view = out[sl]
        for m in range(1, nm):
            view[region & (nearest == m)] = nxt
            nxt += 1
    return out
