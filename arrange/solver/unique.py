"""Sorted distinct values of an integer array. `np.unique(a)` in its plain form asks `numpy.ma` whether `a` is
masked, which loads numpy.ma (some 16 ms in a fresh process) on a solve that has no other use for it."""

from __future__ import annotations

import numpy as np


def sorted_unique(a: np.ndarray) -> np.ndarray:
    """The distinct values of the integer array `a` (flattened), sorted: what `np.unique(a)` returns."""
    s = np.sort(np.asarray(a).ravel())
    if len(s) < 2:
        return s
    keep = np.empty(len(s), dtype=bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]
