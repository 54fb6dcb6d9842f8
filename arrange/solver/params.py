"""The parameters of a solve: `SolveParams` with the common ones and, nested, each method's own.

Pure data with no import beyond the standard library, so the command line's `--help` and a job description
stay quick. Every class checks its fields when made and names the field that is off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

METHODS = ("mip", "pulp", "shaking", "greedy", "bruteforce", "heuristic")
# A demo's mip search ends by work, so that the seed decides the plan; the clock only caps it. 300 nodes per
# phase end each of the 24 32-piece chess rearrangements (data/rearrange/chess at the board's pick_cost) within
# 32 s; DEMO_TIME_LIMIT leaves room for a slower machine.
DEMO_NODE_LIMIT = 300
DEMO_TIME_LIMIT = 60.0  # s per solve
DEMO_METHODS = ("mip", "greedy", "shaking", "heuristic")  # the tour solvers a demo may plan with
HEURISTIC_TIME_LIMIT = 50.0  # seconds for tour + bound when the caller gives none (binds from about 1,500 pairs)


def node_limit_ok(value: object) -> bool:
    """None (no limit) or a positive integer (not a bool)."""
    return value is None or (isinstance(value, int) and not isinstance(value, bool) and value >= 1)


@dataclass(frozen=True)
class HeuristicParams:
    """Tunables of the iterated local search (method heuristic, and the start of method mip).

    rounds: perturbation rounds (None: `rounds_scale` * (n / 100) ** `rounds_power` for n items, clamped
    to `min_rounds`..`max_rounds`: larger problems need more rounds per item to reach the same gap; the
    mip start of the link model takes its own count, about n * n / 32, when `rounds` is None);
    neighbours: candidate list length; max_bridge: longest run of pairs moved by one kick;
    reassign_every: rounds between placeholder re-assignments (0: only at the start and end);
    max_reassign_n: largest item count for which the assignment is used;
    chunk: rounds per compiled call (the time cap is checked between chunks);
    place_kicks: per mille of kicks that re-choose a placeholder (typed or spare problems only);
    accept_ppm: a round that ends within this many parts per million of the best tour is kept, at up to
    `accept_ref_n` items; above, the window shrinks as accept_ref_n / n (a kick moves a few pairs, so the
    window follows one pair's share of the tour: 300 ppm at 2,000 pairs lost 0.2 % of length);
    patience, max_strength: every `patience` rounds without progress add a kick step, up to `max_strength`;
    pair_reverse: try reversals of runs of whole pairs also on single-type one-section problems (always on
    otherwise, where 2-opt is often blocked by types or sections).
    The defaults were tuned on the author sets (seed 0, first 100 / 20 instances, CPU time on this machine):
    10 neighbours, Or-opt up to 3 pairs and a 300 ppm acceptance reach 0.075-0.084 % mean gap at 100 pairs
    in 400 rounds (0.057 s), where the earlier 8 / 2 / 0 ppm with pair reversals needed 1200 rounds (0.16 s)
    for 0.074 %; at 300 pairs 0.074 % in 1.6 s against 0.083 % in 2.9 s. Pair reversals, on here, cost
    more than they gave at these settings.
    """

    rounds: int | None = None
    rounds_scale: float = 400.0
    rounds_power: float = 3.2
    min_rounds: int = 400
    max_rounds: int = 100_000
    neighbours: int = 10
    max_bridge: int = 30
    or_len: int = 3
    reassign_every: int = 0
    max_reassign_n: int = 2500
    chunk: int = 256
    place_kicks: int = 500
    accept_ppm: float = 300.0
    accept_ref_n: int = 100
    patience: int = 100
    max_strength: int = 1
    pair_reverse: bool = False

    def __post_init__(self) -> None:
        if self.rounds is not None and self.rounds < 0:
            raise ValueError(f"rounds: expected a non-negative integer or None, got {self.rounds!r}")
        if self.min_rounds < 0:
            raise ValueError(f"min_rounds: expected a non-negative integer, got {self.min_rounds!r}")
        if self.max_rounds < self.min_rounds:
            raise ValueError(f"max_rounds: expected >= min_rounds ({self.min_rounds}), got {self.max_rounds!r}")
        if not self.rounds_scale >= 0:
            raise ValueError(f"rounds_scale: expected >= 0, got {self.rounds_scale!r}")
        if not 0 <= self.rounds_power <= 4:
            raise ValueError(f"rounds_power: expected 0..4, got {self.rounds_power!r}")
        if self.neighbours < 1:
            raise ValueError(f"neighbours: expected at least 1, got {self.neighbours!r}")
        if self.max_bridge < 1:
            raise ValueError(f"max_bridge: expected at least 1, got {self.max_bridge!r}")
        if not 1 <= self.or_len <= 10:
            raise ValueError(f"or_len: expected 1..10, got {self.or_len!r}")
        if not 0 <= self.place_kicks <= 1000:
            raise ValueError(f"place_kicks: expected 0..1000 (per mille), got {self.place_kicks!r}")
        if not 0 <= self.accept_ppm <= 1e5:
            raise ValueError(f"accept_ppm: expected 0..100000, got {self.accept_ppm!r}")
        if self.accept_ref_n < 1:
            raise ValueError(f"accept_ref_n: expected at least 1, got {self.accept_ref_n!r}")
        if self.patience < 1 or self.max_strength < 1:
            raise ValueError(f"patience, max_strength: expected >= 1, got {self.patience!r}, {self.max_strength!r}")
        if self.chunk < 1:
            raise ValueError(f"chunk: expected at least 1, got {self.chunk!r}")
        if self.reassign_every < 0:
            raise ValueError(f"reassign_every: expected >= 0, got {self.reassign_every!r}")

    def round_count(self, n_items: int) -> int:
        """The rounds run on a problem of `n_items` items."""
        if self.rounds is not None:
            return self.rounds
        want = int(round(self.rounds_scale * (n_items / 100.0) ** self.rounds_power))
        return min(self.max_rounds, max(self.min_rounds, want))


@dataclass(frozen=True)
class BoundParams:
    """Tunables of the LP bound of method heuristic.

    k: candidate links per node (nearest on the other side); max_add: most links priced in per round
    (None: max(400, n)); max_rounds: LP solves at most; max_cuts: cuts added per separation round;
    price_every: LP rounds between pricings while cuts are still found (each pricing gives a valid bound);
    mincut_first_n: largest item count separated with exact min cuts from the first round (above it, support
    components first, min cuts once they are exhausted); mincut_max_n: largest item count for min cuts at all;
    arc_max_arcs: largest arc model (typed problems) whose LP is built, else only a simple bound.
    """

    k: int = 8
    max_add: int | None = None
    max_rounds: int = 1000
    max_cuts: int = 1000
    price_every: int = 8
    mincut_first_n: int = 500
    mincut_max_n: int = 100_000
    arc_max_arcs: int = 2_000_000

    def __post_init__(self) -> None:
        if self.k < 1:
            raise ValueError(f"k: expected at least 1, got {self.k!r}")
        if self.max_add is not None and self.max_add < 1:
            raise ValueError(f"max_add: expected at least 1 or None, got {self.max_add!r}")
        if self.max_rounds < 1:
            raise ValueError(f"max_rounds: expected at least 1, got {self.max_rounds!r}")
        if self.price_every < 1:
            raise ValueError(f"price_every: expected at least 1, got {self.price_every!r}")
        if self.max_cuts < 1:
            raise ValueError(f"max_cuts: expected at least 1, got {self.max_cuts!r}")
        if min(self.mincut_first_n, self.mincut_max_n, self.arc_max_arcs) < 0:
            raise ValueError(f"mincut_first_n, mincut_max_n, arc_max_arcs: expected >= 0, got {self.mincut_first_n!r}, "
                             f"{self.mincut_max_n!r}, {self.arc_max_arcs!r}")


@dataclass(frozen=True)
class BranchParams:
    """Tunables of the branch and cut shared by the link and the arc model.

    max_lp_rounds: LP solves per node (cuts added between them); max_nodes: node limit; strong_candidates:
    links strong-branched at most per node whose pseudo-costs rest on fewer than `reliability` observations
    (None: 4, or 8 from 150 pairs of the link model on, where the trees are larger and wider strong branching
    repays its LPs), trying stops after `lookahead` candidates without a better score; rebuild_share: the
    LP is rebuilt on the columns still alive once fewer than this share of its columns survive the
    reduced-cost test against the incumbent (the link model: per-solve overhead in HiGHS grows with the
    column count, fixed columns included).
    """

    max_lp_rounds: int = 400
    max_nodes: int = 100_000
    strong_candidates: int | None = None
    reliability: int = 4
    lookahead: int = 4
    rebuild_share: float = 0.7

    def __post_init__(self) -> None:
        if self.max_lp_rounds < 1:
            raise ValueError(f"max_lp_rounds: expected at least 1, got {self.max_lp_rounds!r}")
        if self.max_nodes < 1:
            raise ValueError(f"max_nodes: expected at least 1, got {self.max_nodes!r}")
        if self.strong_candidates is not None and self.strong_candidates < 0:
            raise ValueError(f"strong_candidates: expected >= 0 or None, got {self.strong_candidates!r}")
        if self.reliability < 0 or self.lookahead < 1:
            raise ValueError(f"reliability, lookahead: expected >= 0 and >= 1, got {self.reliability!r}, "
                             f"{self.lookahead!r}")
        if not 0.0 <= self.rebuild_share <= 1.0:
            raise ValueError(f"rebuild_share: expected 0..1, got {self.rebuild_share!r}")


@dataclass(frozen=True)
class LinkParams:
    """Tunables of the exact link model (one type, one section, n = m).

    k: candidate links per node (nearest on the other side); max_add: most links priced in per round;
    max_lp_rounds: LP solves of the root cut-and-price loop; guided_rounds / guided_scale: rounds of the
    local search on the links of smallest reduced cost before branching (at most guided_scale * n * n).
    """

    k: int = 8
    max_add: int = 400
    max_lp_rounds: int = 400
    guided_rounds: int = 4000
    guided_scale: float = 0.03

    def __post_init__(self) -> None:
        if self.k < 1:
            raise ValueError(f"k: expected at least 1, got {self.k!r}")
        if self.max_add < 1:
            raise ValueError(f"max_add: expected at least 1, got {self.max_add!r}")
        if self.max_lp_rounds < 1:
            raise ValueError(f"max_lp_rounds: expected at least 1, got {self.max_lp_rounds!r}")
        if self.guided_rounds < 0 or not self.guided_scale >= 0:
            raise ValueError(f"guided_rounds, guided_scale: expected >= 0, got {self.guided_rounds!r}, "
                             f"{self.guided_scale!r}")


@dataclass(frozen=True)
class ArcParams:
    """Tunables of the directed arc model (types, spares, sections): max_lp_rounds of cut rounds at the
    root; max_mip_rounds of integer solves with cuts in between (the pulp method)."""

    max_lp_rounds: int = 50
    max_mip_rounds: int = 200

    def __post_init__(self) -> None:
        if self.max_lp_rounds < 1 or self.max_mip_rounds < 1:
            raise ValueError(f"max_lp_rounds, max_mip_rounds: expected >= 1, got {self.max_lp_rounds!r}, "
                             f"{self.max_mip_rounds!r}")


@dataclass(frozen=True)
class ShakingParams:
    """The exhaustive method: refuse problems with more than `max_orders` section-respecting orders; with
    `prune`, skip orders by a lower bound instead of enumerating all."""

    max_orders: int = 2_000_000
    prune: bool = False

    def __post_init__(self) -> None:
        if self.max_orders < 1:
            raise ValueError(f"max_orders: expected at least 1, got {self.max_orders!r}")


@dataclass(frozen=True)
class PulpParams:
    """The pulp method: `solver`, a PuLP solver name (CBC, HiGHS, GUROBI, CPLEX, ...)."""

    solver: str = "CBC"

    def __post_init__(self) -> None:
        if not self.solver:
            raise ValueError("solver: expected a PuLP solver name, got an empty string")


@dataclass(frozen=True)
class SolveParams:
    """One solve: the method, what every method reads (time limit, gap, threads, seed, output, warm start),
    and each method's own parameters, nested: `SolveParams(method="heuristic", heuristic=HeuristicParams(...))`.
    `buffer_uses` belongs to the rearrangement mip: items a placeholder may hold in passing (None: by size).
    `node_limit` belongs to method mip: branch-and-bound nodes of the search (on a rearrangement, per phase;
    on the other problems it caps `branch.max_nodes`; None: no limit). A node limit bounds the work, not the time:
    a solve that ends by it, or by a proof, gives the same answer on every run; one cut by the time limit
    may not."""

    method: str = "mip"
    time_limit: float | None = None
    rel_gap: float = 0.0
    threads: int = 1
    seed: int = 0
    verbose: bool = False
    warm_start: bool = True  # mip: start from a heuristic tour
    buffer_uses: int | None = None
    node_limit: int | None = None
    heuristic: HeuristicParams = field(default_factory=HeuristicParams)
    bound: BoundParams = field(default_factory=BoundParams)
    links: LinkParams = field(default_factory=LinkParams)
    arcs: ArcParams = field(default_factory=ArcParams)
    branch: BranchParams = field(default_factory=BranchParams)
    shaking: ShakingParams = field(default_factory=ShakingParams)
    pulp: PulpParams = field(default_factory=PulpParams)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method: unknown method {self.method!r} (choose from {', '.join(METHODS)})")
        if self.time_limit is not None and not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise ValueError(f"time_limit: expected a positive number of seconds, got {self.time_limit!r}")
        if not (0.0 <= self.rel_gap < 1.0):
            raise ValueError(f"rel_gap: expected 0 <= rel_gap < 1, got {self.rel_gap!r}")
        if self.threads < 1:
            raise ValueError(f"threads: expected at least 1, got {self.threads!r}")
        if self.seed < 0:
            raise ValueError(f"seed: expected a non-negative integer, got {self.seed!r}")
        if self.buffer_uses is not None and self.buffer_uses < 0:
            raise ValueError(f"buffer_uses: expected a non-negative integer, got {self.buffer_uses!r}")
        if not node_limit_ok(self.node_limit):
            raise ValueError(f"node_limit: expected a positive integer, got {self.node_limit!r}")
        if self.node_limit is not None and self.method != "mip":
            raise ValueError(f"node_limit: only method 'mip' has a branch-and-bound search to limit, not "
                             f"{self.method!r}")
        for name, kind in (("heuristic", HeuristicParams), ("bound", BoundParams), ("links", LinkParams),
                           ("arcs", ArcParams), ("branch", BranchParams), ("shaking", ShakingParams),
                           ("pulp", PulpParams)):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"{name}: expected a {kind.__name__}, got {getattr(self, name)!r}")
