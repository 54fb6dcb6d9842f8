"""Shared scene machinery (pure data, no simulator): seeded scattering without overlaps, range checks, and
reading which slot holds which object from true poses (the poses come from `arrange.sim.scene`).

Sampling draws only from the numpy Generator it is given.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from arrange.scenes.spec import ObjectPose, SceneSpec, Slot

Region = Callable[[float, float, float], bool]  # (x, y, footprint radius) -> inside?


class SceneError(ValueError):
    """A scene cannot be sampled as configured (too crowded, nothing fits); the message says which field."""


def check_range(cls: str, name: str, value: float, lo: float, hi: float) -> None:
    """Raise ValueError naming `cls.name` unless lo <= value <= hi."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not (lo <= value <= hi):
        raise ValueError(f"{cls}.{name}: expected a number in [{lo}, {hi}], got {value!r}")


def check_int(cls: str, name: str, value: int, lo: int, hi: int) -> None:
    """Raise ValueError naming `cls.name` unless value is an int with lo <= value <= hi."""
    if isinstance(value, bool) or not isinstance(value, int) or not (lo <= value <= hi):
        raise ValueError(f"{cls}.{name}: expected an integer in [{lo}, {hi}], got {value!r}")


def scatter(
    rng: np.random.Generator,
    radii: Sequence[float],
    bounds: tuple[float, float, float, float],
    inside: Region,
    min_dist: float,
    what: str,
    avoid: Sequence[tuple[float, float]] = (),
    tries_per_object: int = 4000,
) -> list[tuple[float, float]]:
    """Place one point per footprint radius uniformly (by area) in a region, all `min_dist` apart.

    `bounds` = (xmin, xmax, ymin, ymax) encloses the region; `inside(x, y, r)` says whether a
    footprint of radius r at (x, y) is allowed; points in `avoid` keep `min_dist` too.
    Rejection sampling with a bounded number of draws; SceneError when the region is too crowded.
    """
    xmin, xmax, ymin, ymax = bounds
    placed: list[tuple[float, float]] = []
    others = np.array(list(avoid), dtype=float).reshape(-1, 2)
    pts = np.zeros((0, 2))
    d2 = min_dist * min_dist
    for k, r in enumerate(radii):
        for _ in range(tries_per_object):
            x = float(rng.uniform(xmin, xmax))
            y = float(rng.uniform(ymin, ymax))
            if not inside(x, y, r):
                continue
            if len(pts) and np.min(np.sum((pts - (x, y)) ** 2, axis=1)) < d2:
                continue
            if len(others) and np.min(np.sum((others - (x, y)) ** 2, axis=1)) < d2:
                continue
            placed.append((x, y))
            pts = np.array(placed)
            break
        else:
            raise SceneError(
                f"{what}: could not place object {k + 1} of {len(radii)} at least {min_dist} m apart "
                f"after {tries_per_object} draws; use fewer objects, a smaller min_dist or a larger region"
            )
    return placed


def seed_label(rng: np.random.Generator) -> int:
    """A reproducible label of the generator: its seed sequence's entropy when that is a small int, else -1."""
    seq = getattr(rng.bit_generator, "seed_seq", None)
    ent = getattr(seq, "entropy", None)
    return int(ent) if isinstance(ent, int) and 0 <= ent < 2**63 else -1


def split_counts(rng: np.random.Generator, total: int, parts: int, minimum: int, what: str) -> list[int]:
    """A random split of `total` into `parts` counts, each at least `minimum`."""
    if parts * minimum > total:
        raise ValueError(f"{what}: cannot split {total} into {parts} parts of at least {minimum}")
    extra = rng.multinomial(total - parts * minimum, np.full(parts, 1.0 / parts))
    return [minimum + int(e) for e in extra]


def initial_position(spec: SceneSpec, k: int) -> tuple[float, float, float]:
    """Where object k is put when the scene is built (the conveyor starts later sections up the belt)."""
    ob = spec.objects[k]
    pitch = float(spec.extras.get("belt_pitch", 0.0))
    return (ob.pos[0], ob.pos[1] + pitch * ob.section, ob.pos[2])


# --- states from true poses (the simulator side reads the poses; verification and tests only) ---------------


def slot_of(xy: Sequence[float], z: float, slots: Sequence[Slot], z_tol: float = 0.008) -> int | None:
    """Index of the slot whose inner area holds a perceived point and whose surface the object stands on."""
    for k, s in enumerate(slots):
        if s.covers(xy) and abs(z - s.pos[2]) <= z_tol:
            return k
    return None


def in_slot(pose: ObjectPose, slot: Slot, z_tol: float = 0.01) -> bool:
    """The object stands upright in the slot: base centre inside its inner area, base at its surface."""
    return (
        pose.upright
        and slot.covers(pose.pos)
        and abs(pose.pos[2] - slot.pos[2]) <= z_tol
    )


def slot_holders(poses: Sequence[ObjectPose], slots: Sequence[Slot]) -> dict[str, int | None]:
    """For each slot name the index of the (first) object standing upright in it, or None."""
    out: dict[str, int | None] = {}
    for sl in slots:
        hits = [k for k, p in enumerate(poses) if in_slot(p, sl)]
        out[sl.name] = hits[0] if hits else None
    return out


def placement_errors(poses: Sequence[ObjectPose], slots: Sequence[Slot]) -> dict[str, float]:
    """For each occupied slot, the distance (m) in xy from the slot centre to its object's base centre."""
    out = {}
    by_name = {s.name: s for s in slots}
    for name, k in slot_holders(poses, slots).items():
        if k is not None:
            sl = by_name[name]
            out[name] = math.hypot(poses[k].pos[0] - sl.pos[0], poses[k].pos[1] - sl.pos[1])
    return out
