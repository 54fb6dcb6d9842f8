"""What perception reports: typed objects with world positions, and the blobs it could not classify.

Plain data with no image or simulator code, so that the scene tasks can read a state from it and
anything downstream can use it without loading OpenCV.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass


class PerceptionError(RuntimeError):
    """Perception cannot give what a plan needs (unknown objects, missing or surplus types)."""


class UnknownObjects(PerceptionError):
    """The frame holds objects that could not be classified; the message lists them."""


class NothingToMove(PerceptionError):
    """Every perceived object already stands where the target wants it (or none is in reach)."""


@dataclass(frozen=True)
class Piece:
    """A classified object: its type, the centre of its base on the support (world xy, m) and support z."""

    type: str
    xy: tuple[float, float]
    z: float
    height: float
    confidence: float
    pixel: tuple[float, float]
    occluded: bool = False  # touches something too tall to be an object (e.g. the arm)
    tilt: float = 0.0  # rad: how far its top leans from level (`Detection.top_tilt`; flat tops only mean a lean)


@dataclass(frozen=True)
class Lying:
    """An object lying on its side, as the top view shows it: the centre of its base end (the higher end, where
    a chess piece's weighted foot is), the unit direction from there along its body, its length and width."""

    base: tuple[float, float]
    axis: tuple[float, float]
    length: float
    width: float
    tops: tuple[float, ...] = ()  # its highest point above the support in equal bands from the foot to the top

    def point(self, s: float) -> tuple[float, float]:
        """The world xy `s` metres from the base end along the body."""
        return (self.base[0] + s * self.axis[0], self.base[1] + s * self.axis[1])

    def top_at(self, s: float) -> float:
        """Its highest point above the support `s` metres from the foot (0 when not measured)."""
        if not self.tops:
            return 0.0
        k = int(s / self.length * len(self.tops))
        return self.tops[min(max(k, 0), len(self.tops) - 1)]


@dataclass(frozen=True)
class UnknownObject:
    """A blob that could not be classified with confidence (or is only partly visible), never guessed."""

    xy: tuple[float, float]
    z: float
    height: float
    pixel: tuple[float, float]
    reason: str
    best_guess: str
    confidence: float
    partial: bool = False
    lying: Lying | None = None  # it looks like an object lying on its side (one that can be stood up)
    upside_down: bool = False  # it looks like a `best_guess` standing on its head (one that can be laid down)


@dataclass(frozen=True)
class Pieces:
    """Everything perception found in one frame: classified pieces and unknown objects."""

    pieces: tuple[Piece, ...]
    unknown: tuple[UnknownObject, ...] = ()

    def __len__(self) -> int:
        return len(self.pieces)

    def counts(self) -> Counter[str]:
        return Counter(p.type for p in self.pieces)

    def require_known(self) -> Pieces:
        """Self if every object is classified and fully visible; otherwise PerceptionError listing the others."""
        if self.unknown:
            lines = [f"unknown object at ({u.xy[0]:.3f}, {u.xy[1]:.3f}) m, pixel ({u.pixel[0]:.0f}, {u.pixel[1]:.0f}):"
                     f" {u.reason} (nearest type {u.best_guess})" for u in self.unknown]
            raise UnknownObjects("cannot plan from this frame: " + "; ".join(lines))
        return self
