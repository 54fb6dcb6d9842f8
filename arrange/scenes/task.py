"""What a scene's task answers for a run: its target, how a state is read (from perception's pieces and from
true poses), whether a state meets the target with the differences named, which objects a run needs, and how
the objects are presented to the arm (all at once, or one belt stop at a time).

The pipeline, verification and the report ask the task; they never ask which scene it is. A new scene is a new
module in `arrange/scenes/` with its task, registered in `arrange.scenes.SCENES`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from arrange.perceived import Piece, Pieces
from arrange.scenes.spec import ObjectPose, SceneSpec, Slot

if TYPE_CHECKING:
    from arrange.scenes.problems import PerceivedProblem

State = str | dict[str, str | None]  # a FEN placement (chess) or slot name -> class (None: empty)
Region = tuple[tuple[float, float], tuple[float, float]]  # ((x0, x1), (y0, y1)) in the world frame (m)
# select(item_xy, item_types) -> indices of the perceived items a round moves (the rest stay where they are)
Selector = Callable[[list[tuple[float, float]], list[str]], list[int]]


@dataclass(frozen=True)
class Reading:
    """A state as read by one side, whether it is the target, and what differs (one line each)."""

    state: State
    correct: bool
    problems: tuple[str, ...] = ()


@dataclass(frozen=True)
class Stage:
    """One presentation of objects to the arm: the whole scene at once, or one stop of the belt.

    `region`: only pieces inside it are moved (None: anywhere); `present`: the belt brings `section` into
    reach first; `fresh_slots`: only slots that no earlier stage filled take objects; `waits`: the objects
    wait for the arm (False: the belt moves on, so a frame with unknown blobs is planned without them).
    """

    section: int
    region: Region | None = None
    present: bool = False
    fresh_slots: bool = False
    waits: bool = True


class Task(Protocol):
    """The questions the pipeline, verification and the report put to a scene."""

    @property
    def spec(self) -> SceneSpec: ...

    def target(self) -> State:
        """The target state (what `report.json` calls `target`)."""
        ...

    def needed_moves(self) -> int:
        """How many moves the target needs from the scene as sampled (the progress total)."""
        ...

    def stages(self) -> tuple[Stage, ...]:
        """How the objects are presented to the arm, in order."""
        ...

    def plan_problem(self, pieces: Pieces, spec: SceneSpec, stage: Stage) -> PerceivedProblem:
        """The problem of one round from one frame's pieces, over the slots of `spec` (the scene without the
        slots a round may not use); PerceptionError (NothingToMove, UnknownObjects, ...) when there is none."""
        ...

    def selector(self, pieces: Pieces, slots: Sequence[Slot]) -> Selector | None:
        """Which perceived items a round should move into `slots` when there are more than the target needs
        (None: all)."""
        ...

    def read(self, pieces: Pieces) -> Reading:
        """The state as perception reads it from one frame's pieces, checked against the target."""
        ...

    def unsettled(self, pieces: Pieces) -> tuple[tuple[Piece, str], ...]:
        """Pieces in a slot of their own type that the reading does not count as placed (a packing object leaning
        on a wall), with the slot's name: a plan would leave them where they are."""
        ...

    def read_truth(self, poses: Sequence[ObjectPose], extra: Sequence[tuple[str, ObjectPose]] = ()) -> Reading:
        """The state from the objects' true poses (spec order, then `extra` objects the spec does not list, as
        (type, pose); verification only), checked against the target."""
        ...

    def by_section(self) -> bool:
        """Whether the report lists its moves by group (belt stop)."""
        ...
