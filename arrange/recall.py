"""What the camera last typed where: an object a neighbour's pick left leaning keeps the type it was read with.

A pick from a full tray can push the objects beside it (the fingers reach past the compartment walls); one left
leaning on a wall is no longer typed by perception, and a plan that goes around it leaves it in the wrong
compartment. The run keeps, for every typed object, where it was last read; an untyped blob standing within
RECALL_DISTANCE of such a spot, with that type as its nearest guess and no typed object there now, is planned as
that object. An object the arm set down in a compartment is remembered there too, before any reading (a later
pick beside it may push it over at once): a blob of its guess anywhere in that compartment, with nothing typed
in it, is that object, unless it is read lying on its side: then it is stood up, not put back (seen lying near
where it stood typed, it leans there). Only plans use it: the verdicts are read from the camera alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, replace

from arrange.perceived import Piece, Pieces, UnknownObject
from arrange.scenes.spec import Slot

RECALL_DISTANCE = 0.008  # m: a leaning object's top view moves a few mm; one lying on its side moves 1.5 cm or more


@dataclass(frozen=True)
class Seen:
    """A typed object as last read, and its yaw then (None: a round kind); `slot`: the compartment the arm set it
    down in (None: it was read where it was found); `read`: whether the camera typed it since it was set down."""

    piece: Piece
    yaw: float | None
    slot: Slot | None = None
    read: bool = True

    @property
    def type(self) -> str:
        return self.piece.type

    @property
    def xy(self) -> tuple[float, float]:
        return self.piece.xy

    def holds(self, xy: tuple[float, float]) -> bool:
        """Whether an object seen at `xy` stands where this one was: near its spot, or in its compartment."""
        return math.dist(self.xy, xy) <= RECALL_DISTANCE or (self.slot is not None and self.slot.covers(xy))


def remember(memory: tuple[Seen, ...], pieces: Pieces, yaws: Mapping[tuple[float, float], float],
             hidden: Callable[[Seen], bool]) -> tuple[Seen, ...]:
    """The memory after a reading: every typed object as read now (one read in the compartment it was set down in
    keeps it); an earlier entry stays while an untyped blob stands where it was, or the view of its spot is
    `hidden` (the arm over it), and nothing typed stands there."""
    now = tuple(Seen(p, yaws.get(p.pixel), next((s.slot for s in memory if s.slot is not None and s.type == p.type
                                                 and s.holds(p.xy)), None)) for p in pieces.pieces)
    kept = tuple(s for s in memory if not any(s.holds(p.xy) for p in pieces.pieces)
                 and (any(s.holds(u.xy) for u in pieces.unknown) or hidden(s)))
    return now + kept


def set_down(memory: tuple[Seen, ...], piece: Piece, slot: Slot, yaw: float | None) -> tuple[Seen, ...]:
    """The memory after the arm carried `piece` (as read) into `slot` and let go there at `yaw`: it stands in the
    compartment, and no longer where it was read."""
    there = Seen(replace(piece, xy=(float(slot.pos[0]), float(slot.pos[1])), z=float(slot.pos[2])), yaw, slot, False)
    return tuple(s for s in memory if not _near(s.xy, [piece.xy]) and not s.holds(there.xy)) + (there,)


def recall(memory: tuple[Seen, ...], pieces: Pieces) -> tuple[Pieces, tuple[tuple[UnknownObject, Seen], ...]]:
    """The reading with every untyped blob that stands where memory has an object of its nearest type (and no
    typed object stands) read as that object, at the blob's place; and the pairs recalled. A blob only partly in
    view, or seen standing on its head, is left as it is; one seen lying only near a spot where it was typed."""
    typed = [p.xy for p in pieces.pieces]
    found: list[tuple[UnknownObject, Seen]] = []
    left: list[UnknownObject] = []
    for u in pieces.unknown:
        match = [s for s in memory if s.type == u.best_guess and not any(map(s.holds, typed))
                 and (s.holds(u.xy) if u.lying is None else s.read and _near(s.xy, [u.xy]))]
        if match and not u.partial and not u.upside_down:  # one on its head is laid down first
            found.append((u, min(match, key=lambda s: math.dist(s.xy, u.xy))))
        else:
            left.append(u)
    if not found:
        return pieces, ()
    more = tuple(as_seen(s, u) for u, s in found)
    return replace(pieces, pieces=pieces.pieces + more, unknown=tuple(left)), tuple(found)


def _near(xy: tuple[float, float], others: Iterable[tuple[float, float]]) -> bool:
    return any(math.dist(xy, o) <= RECALL_DISTANCE for o in others)


def as_seen(s: Seen, u: UnknownObject) -> Piece:
    """The remembered object `s` where the untyped blob `u` stands now."""
    return replace(s.piece, xy=u.xy, pixel=u.pixel, confidence=u.confidence, occluded=False)


def set_down_where(memory: tuple[Seen, ...], u: UnknownObject) -> Seen | None:
    """The object of `u`'s nearest guess that the arm set down in the compartment where `u` stands (None: none)."""
    return next((s for s in memory if s.slot is not None and s.type == u.best_guess and s.slot.covers(u.xy)), None)
