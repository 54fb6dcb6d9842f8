"""What a solve counted on its way, one frozen type per method (`Solution.stats`); pure data."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field


@dataclass(frozen=True)
class SearchStats:
    """The iterated local search: rounds done, its seconds, the tour's cost and the moves that improved it."""

    rounds: int
    seconds: float
    cost: float
    moves_2opt: int = 0
    moves_oropt: int = 0
    moves_spare: int = 0
    moves_pair_reverse: int = 0
    moves_place_swap: int = 0
    lap_gains: int = 0


@dataclass(frozen=True)
class LPBound:
    """A lower bound on the optimal tour cost and how it was reached.

    model: "links", "arcs" or "simple"; complete: the LP was solved to the end (no violated subtour cut
    among those separated, no link of negative reduced cost), so `bound` is the LP value itself.
    """

    bound: float
    rounds: int
    cuts: int
    priced: int
    seconds: float
    complete: bool
    model: str
    message: str = ""


@dataclass(frozen=True)
class HeuristicStats:
    """Method heuristic: the local search and the LP bound that followed it."""

    search: SearchStats
    bound: LPBound


@dataclass(frozen=True)
class BranchStats:
    """The branch and cut: nodes solved, LP columns at the end, LP solves and cuts at the nodes, strong-branching
    LPs, LP rebuilds, columns fixed by node reduced costs, node LPs without a verdict, and nodes whose LP stopped
    at a tour within its tolerances (branched on, or left in the bound when nothing was left to branch on)."""

    nodes: int = 0
    columns: int = 0
    lp_rounds: int = 0
    cuts: int = 0
    strong_lps: int = 0
    rebuilds: int = 0
    node_fixed: int = 0
    lp_failures: int = 0
    tolerance_branches: int = 0
    tolerance_unresolved: int = 0


@dataclass(frozen=True)
class LinkStats:
    """Method mip on the link model: links in all, the root's cut-and-price loop (cuts, LP rounds, links priced
    in, its bound, the incumbent then, its seconds), the incumbent after the guided search, the links kept after
    reduced-cost fixing, and the branch and cut (None when the root settled it)."""

    links: int
    cuts: int = 0
    lp_rounds: int = 0
    priced: int = 0
    lp_bound: float = float("-inf")
    ub: float = float("inf")
    lp_seconds: float = 0.0
    guided_ub: float = float("inf")
    kept_links: int = 0
    branch: BranchStats | None = None


@dataclass(frozen=True)
class ArcStats:
    """Method mip or pulp on the arc model: arcs, root cuts and LP rounds, arcs fixed by reduced costs, integer
    solves (pulp), and the branch and cut (mip; None when the root settled it)."""

    arcs: int
    cuts: int = 0
    lp_rounds: int = 0
    fixed_arcs: int = 0
    mip_solves: int = 0
    branch: BranchStats | None = None


@dataclass(frozen=True)
class ShakingStats:
    """The exhaustive method: section-respecting orders, assignments solved, search nodes (pruned only)."""

    orders: int
    assignments: int
    nodes: int = 0


@dataclass(frozen=True)
class RearrangeStats:
    """A rearrangement solve: its named counts (they differ by method)."""

    counts: Mapping[str, float] = field(default_factory=dict)


SolveStats = SearchStats | HeuristicStats | LinkStats | ArcStats | ShakingStats | RearrangeStats
