"""Objects lying on their side: from an unclassified detection's points, which way it points and where its foot is.

A dropped or knocked-over object shows as a low, elongated blob that matches no upright type. The principal axis
of its top-view points gives its direction and length (for a body about as wide as long, the axis of its flat top
strip); the higher end is its base (a chess piece's foot is its widest part, a prism's two ends are alike). That
is all a stand-up move needs: its type is read once it stands.
"""

from __future__ import annotations

import numpy as np

from arrange.perceived import Lying

MIN_ELONGATION = 1.15  # length over width of the top view: rounder blobs are not read as lying
LENGTH_RANGE = (0.025, 0.10)  # m, the objects of the scenes, from a packing cross (3 cm) to a king
MAX_HEIGHT = 0.040  # m, a lying object rises at most this far above its support (the widest foot: 3.6 cm; a pawn
# standing is 4.5 cm tall)
END_FRACTION = 0.3  # the share of the length at each end compared for height
PROFILE_BANDS = 10  # bands along the body in which its highest point is measured
RIDGE_DEPTH = 0.002  # m: the points this close to the highest make the top strip of a wide lying body
RIDGE_ELONGATION = 1.4  # length over width of that strip (a prism's top face: 3.2 x 1.6 cm)
END_LOW = 0.55  # an end band below this share of the body's top is something beside it (a tray wall: 1.4 cm
# beside a lying prism's 2.8 cm; a lying bishop's head, the lowest end of a piece, rises at least 1.8 cm of 3.3)


def lying_pose(points: np.ndarray) -> Lying | None:
    """The lying reading of an object's points (world x, y, height above support; N x 3), or None when they do
    not look like one object lying on its side (too round, too short or long, too high)."""
    if points.shape[0] < 30:
        return None
    xy = points[:, :2]
    h = points[:, 2]
    if float(np.percentile(h, 98)) > MAX_HEIGHT:
        return None
    c = xy.mean(axis=0)
    u = _major_axis(xy)
    length, width, t, t0, t1 = _extent(xy, c, u)
    if length < MIN_ELONGATION * width:
        # as long as it is wide (a hexagonal prism, a cross): its top is a flat strip along its axis
        ridge = xy[h >= float(np.percentile(h, 99)) - RIDGE_DEPTH]
        if ridge.shape[0] < 15:
            return None
        ur = _major_axis(ridge)
        r_len, r_wid, *_ = _extent(ridge, ridge.mean(axis=0), ur)
        if r_len < RIDGE_ELONGATION * r_wid:
            return None
        u = ur
        length, width, t, t0, t1 = _extent(xy, c, u)
    # a wall or an edge next to one end (the tray's, 1 cm high) joins the blob as a low strip: cut off end bands
    # far lower than the body, then measure again along the same axis
    keep = _body_span(t, t0, length, h)
    if keep is not None:
        xy, h = xy[keep], h[keep]
        c = xy.mean(axis=0)
        length, width, t, t0, t1 = _extent(xy, c, u)
    if not (LENGTH_RANGE[0] <= length <= LENGTH_RANGE[1]):
        return None
    lo = h[t <= t0 + END_FRACTION * length]
    hi = h[t >= t1 - END_FRACTION * length]
    if lo.size == 0 or hi.size == 0:
        return None
    if float(np.percentile(hi, 90)) > float(np.percentile(lo, 90)):
        u, (t0, t1) = -u, (-t1, -t0)
    base = c + t0 * u
    band = np.clip(((xy - base) @ u / length * PROFILE_BANDS).astype(int), 0, PROFILE_BANDS - 1)
    tops = np.zeros(PROFILE_BANDS)
    np.maximum.at(tops, band, h)
    return Lying((float(base[0]), float(base[1])), (float(u[0]), float(u[1])), float(length), float(width),
                 tuple(float(v) for v in tops))


def _body_span(t: np.ndarray, t0: float, length: float, h: np.ndarray) -> np.ndarray | None:
    """The points to keep when bands at either end are all lower than END_LOW of the body's highest band (a wall
    beside it), or None when no end band is that low."""
    band = np.clip(((t - t0) / max(length, 1e-9) * PROFILE_BANDS).astype(int), 0, PROFILE_BANDS - 1)
    tops = np.zeros(PROFILE_BANDS)
    np.maximum.at(tops, band, h)
    low = tops < END_LOW * tops.max()
    first, last = 0, PROFILE_BANDS - 1
    while first < last and low[first]:
        first += 1
    while last > first and low[last]:
        last -= 1
    if first == 0 and last == PROFILE_BANDS - 1:
        return None
    return (band >= first) & (band <= last)


def _major_axis(xy: np.ndarray) -> np.ndarray:
    """The unit direction of the points' largest spread."""
    _, vecs = np.linalg.eigh(np.cov((xy - xy.mean(axis=0)).T))
    return vecs[:, 1]


def _extent(xy: np.ndarray, c: np.ndarray, u: np.ndarray) -> tuple[float, float, np.ndarray, float, float]:
    """Length along u and width across it (1st to 99th percentile), the points' coordinates along u and its ends."""
    t = (xy - c) @ u
    w = (xy - c) @ np.array([-u[1], u[0]])
    t0, t1 = float(np.percentile(t, 1)), float(np.percentile(t, 99))
    w0, w1 = float(np.percentile(w, 1)), float(np.percentile(w, 99))
    return t1 - t0, w1 - w0, t, t0, t1
