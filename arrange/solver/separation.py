"""Violated subtour cuts of an LP answer, for the link model (undirected) and the arc model (directed).

Two steps, the same for both: the connected parts of the answer's support that hold none of the roots
(start, end) give cuts at once; when the support is connected, exact minimum cuts from the start (max flow,
`flows.source_min_cuts`) give the node sets whose cut value is below the right side.
"""

from __future__ import annotations

import numpy as np

from arrange.solver.flows import components, source_min_cuts
from arrange.solver.unique import sorted_unique


def support_parts(n_nodes: int, u: np.ndarray, v: np.ndarray, roots: tuple[int, ...],
                  members: int | None = None) -> list[np.ndarray]:
    """Node masks of the connected parts of the graph of links u-v that hold none of `roots`; with `members`,
    only parts holding one of the nodes 0..members-1 (the items). In order of each part's smallest node."""
    count, labels = components(n_nodes, u, v)
    if count <= 1:
        return []
    skip = {int(labels[r]) for r in roots}
    held = sorted_unique(labels[:members]).tolist() if members is not None else range(count)
    return [labels == c for c in held if c not in skip]


def min_cut_sets(n_nodes: int, u: np.ndarray, v: np.ndarray, w: np.ndarray, src: int, limit: float,
                 max_cuts: int, directed: bool = False, shrink: bool = False,
                 sinks: int | None = None) -> list[np.ndarray]:
    """Distinct node sets S (without `src`) whose cut w(delta(S)) (w(in(S)) when `directed`) is below `limit`,
    from minimum cuts src -> t for the sinks t (all nodes, or the nodes 0..sinks-1). With `shrink`, links at 1
    are contracted first: where both ends have degree 2 a most violated cut never separates them."""
    if shrink:
        one = w >= 1.0 - 1e-9
        n_sup, sup = components(n_nodes, u[one], v[one])
        if n_sup <= 2:
            return []
    else:
        n_sup, sup = n_nodes, np.arange(n_nodes)
    skip = None
    if sinks is not None:
        skip = np.ones(n_sup, dtype=bool)
        skip[sup[:sinks]] = False
    # directed (the arc model): every item a sink, each with its smallest sink side, as tight as a cut gets
    sides, _ = source_min_cuts(n_sup, sup[u], sup[v], w, int(sup[src]), limit, max_cuts, directed, skip,
                               smallest=directed)
    found: list[np.ndarray] = []
    keys: set[bytes] = set()
    for side in sides:
        node_side = side[sup]
        cross = node_side[v] & ~node_side[u] if directed else node_side[u] != node_side[v]
        if float(w[cross].sum()) >= limit:
            continue
        key = np.packbits(node_side).tobytes()
        if key not in keys:
            keys.add(key)
            found.append(node_side)
    return found
