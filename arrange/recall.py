"""What the camera last typed where: an object a neighbour's pick left leaning keeps the type it was read with.

A pick from a full tray can push the objects beside it (the fingers reach past the compartment walls); one left
leaning on a wall is no longer typed by perception, and a plan that goes around it leaves it in the wrong
compartment. The run keeps, for every typed object, where it was last read; an untyped blob standing within
RECALL_DISTANCE of such a spot, with that type as its nearest guess and no typed object there now, is planned as
that object. Only plans use it: the verdicts are read from the camera alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, replace

from arrange.perceived import Piece, Pieces, UnknownObject

RECALL_DISTANCE = 0.008  # m: a leaning object's top view moves a few mm; one lying on its side moves 1.5 cm or more


@dataclass(frozen=True)
class Seen:
    """A typed object as last read, and its yaw then (None: a round kind)."""

    piece: Piece
    yaw: float | None

    @property
    def type(self) -> str:
        return self.piece.type

    @property
    def xy(self) -> tuple[float, float]:
        return self.piece.xy


def remember(memory: tuple[Seen, ...], pieces: Pieces, yaws: Mapping[tuple[float, float], float],
             hidden: Callable[[Seen], bool]) -> tuple[Seen, ...]:
    """The memory after a reading: every typed object as read now; an earlier entry stays while an untyped blob
    stands where it was, or the view of its spot is `hidden` (the arm over it), and nothing typed stands there."""
    now = tuple(Seen(p, yaws.get(p.pixel)) for p in pieces.pieces)
    kept = tuple(s for s in memory if not _near(s.xy, (p.xy for p in pieces.pieces))
                 and (_near(s.xy, (u.xy for u in pieces.unknown)) or hidden(s)))
    return now + kept


def recall(memory: tuple[Seen, ...], pieces: Pieces) -> tuple[Pieces, tuple[tuple[UnknownObject, Seen], ...]]:
    """The reading with every untyped blob that stands where memory has an object of its nearest type (and no
    typed object stands) read as that object, at the blob's place; and the pairs recalled. A blob only partly in
    view, or seen standing on its head, is left as it is."""
    typed = [p.xy for p in pieces.pieces]
    found: list[tuple[UnknownObject, Seen]] = []
    left: list[UnknownObject] = []
    for u in pieces.unknown:
        match = [s for s in memory if s.type == u.best_guess and _near(s.xy, [u.xy]) and not _near(s.xy, typed)]
        if match and not u.partial and not u.upside_down:  # one on its head is laid down first
            found.append((u, min(match, key=lambda s: math.dist(s.xy, u.xy))))
        else:
            left.append(u)
    if not found:
        return pieces, ()
    more = tuple(replace(s.piece, xy=u.xy, pixel=u.pixel, confidence=u.confidence, occluded=False)
                 for u, s in found)
    return replace(pieces, pieces=pieces.pieces + more, unknown=tuple(left)), tuple(found)


def _near(xy: tuple[float, float], others: Iterable[tuple[float, float]]) -> bool:
    return any(math.dist(xy, o) <= RECALL_DISTANCE for o in others)
