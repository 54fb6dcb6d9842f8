"""The largest one-to-one matching along allowed pairs (rows to columns), by a rectangular assignment."""

from __future__ import annotations

import numpy as np


def matching_size(allowed: np.ndarray) -> int:
    """How many rows of the boolean matrix `allowed` can be matched at once, each to its own column with an
    allowed pair (a rectangular assignment in which a barred pair costs 1)."""
    if allowed.size == 0:
        return 0
    from arrange.solver.linalg import linear_assignment

    barred = (~allowed.astype(bool)).astype(float)
    rows, cols = linear_assignment(barred)
    return int(np.sum(barred[rows, cols] == 0))
