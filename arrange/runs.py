"""What decides a demo run and what it produced: `DemoConfig` in, `DemoResult` out (with its rounds and moves).

Plain frozen data shared by the pipeline (which fills it), the report (which writes it) and the command line.
One seed decides everything: `Seeds.of(seed)` fans it out to scene sampling, camera noise and the solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arrange.faults import parse_faults
from arrange.problem import Problem
from arrange.scenes import SCENES
from arrange.scenes.chess import START_FEN
from arrange.scenes.spec import SceneSpec
from arrange.scenes.task import Reading, State
from arrange.solver.params import DEMO_METHODS, DEMO_NODE_LIMIT, DEMO_TIME_LIMIT, node_limit_ok
from arrange.solver.types import Move, Solution, SolveParams, buffer_passes

DEMOS = tuple(SCENES)  # "chess", "pack", "conveyor"


@dataclass(frozen=True)
class DemoConfig:
    """Everything that decides a run; the manifest stores it so that any run can be regenerated."""

    demo: str = "chess"
    seed: int = 0
    target: str = START_FEN  # chess: FEN (placement field or full FEN)
    from_position: str = ""  # chess: the start placement (the rest of the set in storage); "": a scatter
    scatter_all: bool = False  # chess: scatter the whole 32-piece set, not only what the target needs
    n_classes: int = 4  # pack / conveyor
    n_objects: int = 12  # pack / conveyor
    n_groups: int = 3  # conveyor: belt stops (sections)
    resort: int = 0  # pack: objects that start in a compartment of another class
    method: str = "mip"
    time_limit: float = DEMO_TIME_LIMIT  # s, per solve (a cap: a solve it stops may differ from run to run)
    node_limit: int | None = DEMO_NODE_LIMIT  # mip: branch-and-bound nodes per phase (None: the clock alone)
    repair_rounds: int = 2  # closed loop: extra perceive-plan-execute rounds when the reading is wrong
    noise: bool = False  # camera noise (depth, pose, light) on the overhead camera
    faults: str = ""  # faults to inject, as `--faults` takes them (kind[:count],...; see arrange.faults)
    occupancy: bool = False  # plan from where every object stands (always so with faults, or from a position)
    frames: int = 0  # record a presentation frame every this many simulation steps (0: none)

    def __post_init__(self) -> None:
        if self.demo not in DEMOS:
            raise ValueError(f"demo: expected one of {', '.join(DEMOS)}, got {self.demo!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise ValueError(f"seed: expected a non-negative integer, got {self.seed!r}")
        if self.method not in DEMO_METHODS:
            raise ValueError(f"method: expected one of {', '.join(DEMO_METHODS)}, got {self.method!r}")
        if not (isinstance(self.time_limit, int | float) and 0 < self.time_limit < math.inf):
            raise ValueError(f"time_limit: expected a positive number of seconds, got {self.time_limit!r}")
        if not node_limit_ok(self.node_limit):
            raise ValueError(f"node_limit: expected a positive integer or None, got {self.node_limit!r}")
        if not (isinstance(self.repair_rounds, int) and 0 <= self.repair_rounds <= 5):
            raise ValueError(f"repair_rounds: expected an integer in 0..5, got {self.repair_rounds!r}")
        if not (isinstance(self.frames, int) and 0 <= self.frames <= 100_000):
            raise ValueError(f"frames: expected an integer in 0..100000 (steps between frames), got {self.frames!r}")
        parse_faults(self.faults)  # names a bad kind or count
        self.scene_config()  # the scene's own checks name the field and value

    def scene_config(self) -> Any:
        """The scene's frozen Config for this run (raises ValueError naming a bad field)."""
        return SCENES[self.demo].demo_config(self)

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def solve_params(self, seed: int) -> SolveParams:
        """The parameters of every solve of the run (the node limit only where the method has a search)."""
        return SolveParams(method=self.method, time_limit=self.time_limit, seed=seed,
                           node_limit=self.node_limit if self.method == "mip" else None)


@dataclass(frozen=True)
class Seeds:
    """The run's seed fanned out: scene sampling, camera noise, solver, faults (when and to what)."""

    scene: np.random.SeedSequence
    noise: np.random.SeedSequence
    solver: int
    faults: np.random.SeedSequence

    @staticmethod
    def of(seed: int) -> Seeds:
        scene, noise, solver, faults = np.random.SeedSequence(seed).spawn(4)
        return Seeds(scene, noise, int(solver.generate_state(1, np.uint32)[0]) % (2**31 - 1), faults)


STOOD_UP = "stood up"  # the outcome of a move that stood a lying object up (item and placeholder -1, no slot)
LAID_DOWN = "laid down"  # ... that laid a piece standing on its head on its side (to be stood up next)


@dataclass(frozen=True)
class MoveRecord:
    """One executed pick-and-place (or stand-up): round (0 = the main tour), group (section), item, slot and
    outcome."""

    index: int
    round: int
    section: int
    item: int  # index into the round's problem
    placeholder: int  # index into the round's problem
    slot: str
    type: str
    pick: tuple[float, float]
    outcome: str
    attempts: int
    message: str = ""
    sim_seconds: float = 0.0  # simulated time of the move (from the previous place to this one's retreat)


@dataclass(frozen=True)
class RoundRecord:
    """One perceive-solve-execute round (per belt stop for the conveyor)."""

    round: int
    section: int
    problem: Problem
    slot_indices: tuple[int, ...]
    solution: Solution
    greedy_cost: float
    n_pieces: int
    greedy_tour: tuple[Move, ...] = ()


@dataclass(frozen=True)
class Verdict:
    """The target and both readings of the final state; `correct` only when both agree it is reached."""

    target: State
    perceived: Reading
    ground_truth: Reading

    @property
    def correct(self) -> bool:
        return self.perceived.correct and self.ground_truth.correct


@dataclass(frozen=True)
class ObjectFinal:
    """True final pose of one object (ground truth): base centre, yaw, upright, and the slot it stands in."""

    type: str
    pos: tuple[float, float, float]
    yaw: float
    upright: bool
    slot: str | None


@dataclass(frozen=True)
class Notice:
    """Something the loop noticed on its own (a move that did not end placed, a frame it refused, a reading that
    differed from the target): when (moves done, simulated time) and what."""

    moves_done: int
    sim_time: float
    kind: str  # "move", "frame", "reading" or "look" (a second look with the arm out of the view)
    text: str


@dataclass(frozen=True)
class FaultReport:
    """One injected fault beside what the loop made of it: the first notice after it, and how it was handled
    (`applied` False: the injector found no way to apply it and left the world as it was)."""

    kind: str
    moves_done: int
    sim_time: float
    object: int
    type: str
    note: str
    noticed: Notice | None
    handled: str
    applied: bool = True


@dataclass(frozen=True)
class DemoResult:
    """What a run produced: the scene, the rounds, the moves, the final verdicts, timings and object poses."""

    config: DemoConfig
    spec: SceneSpec
    rounds: tuple[RoundRecord, ...]
    moves: tuple[MoveRecord, ...]
    verdict: Verdict | None
    objects: tuple[ObjectFinal, ...]
    placement_errors: dict[str, float]
    timings: dict[str, float]
    pieces_found: int
    error: str = ""
    frames: int = 0
    extras: dict[str, Any] = field(default_factory=dict)
    stopped: str = ""  # why the run was stopped before its end ("" when it ran to the end)
    faults: tuple[FaultReport, ...] = ()  # every injected fault, when it was noticed and how it was handled

    @property
    def correct(self) -> bool:
        """Both verdicts (perception and ground truth) say the final state is the target."""
        return self.verdict is not None and self.verdict.correct

    @property
    def main_rounds(self) -> tuple[RoundRecord, ...]:
        """The rounds of the main tour (round 0 of each belt stop), without repairs."""
        return tuple(r for r in self.rounds if r.round == 0)


def buffer_moves(result: DemoResult) -> int:
    """The planned moves of an object that moves again in the same plan (to a buffer, or on from one)."""
    return sum(buffer_passes(r.solution.tour) for r in result.rounds)


def nothing_to_move(result: DemoResult) -> bool:
    """The first reading already showed the target (the run's `error` says so, no move was made)."""
    return result.error.startswith("NothingToMove:") and not result.moves
