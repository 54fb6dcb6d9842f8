"""Read a state from perceived pieces: a FEN placement for the board, a slot -> class map for a tray,
and the problem a plan needs (with a clear error when perception cannot support one).

Works on `Pieces` (world xy + type) and the scene's slots only; no simulator data.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import chess

from arrange.perception.locate import PerceptionError, Piece, Pieces, UnknownObject

if TYPE_CHECKING:  # the scene types are only used for annotations; importing them would load the simulator
    from arrange.problem import Problem
    from arrange.scenes.spec import SceneSpec, Slot


@dataclass(frozen=True)
class BoardGeometry:
    """The chess board in the world frame: centre of a1, square size, files along +x and ranks along +y."""

    a1: tuple[float, float] = (0.30, -0.175)
    square: float = 0.05
    top: float = 0.01
    z_tol: float = 0.006  # a piece on the board stands on its top (support height within this)

    def square_of(self, xy: Sequence[float], z: float | None = None) -> str | None:
        """The square name ("e4") under a world point, or None off the board (or not standing on it)."""
        f = round((xy[0] - self.a1[0]) / self.square)
        r = round((xy[1] - self.a1[1]) / self.square)
        if not (0 <= f <= 7 and 0 <= r <= 7):
            return None
        if z is not None and abs(z - self.top) > self.z_tol:
            return None
        return chess.square_name(chess.square(f, r))


@dataclass(frozen=True)
class BoardReading:
    """What stands on the board: FEN placement, plus pieces beside it, unknown blobs and double-occupied squares."""

    placement: str
    squares: dict[str, str]
    off_board: tuple[Piece, ...]
    unknown: tuple[UnknownObject, ...]
    conflicts: tuple[str, ...]


def _symbol(piece_type: str) -> str:
    """FEN letter of a chess type: "wk" -> "K", "bp" -> "p"."""
    if len(piece_type) != 2 or piece_type[0] not in "wb" or piece_type[1] not in "kqrbnp":
        raise PerceptionError(f"type: {piece_type!r} is not a chess piece type (w/b + k q r b n p)")
    return piece_type[1].upper() if piece_type[0] == "w" else piece_type[1]


def read_board(pieces: Pieces, board: BoardGeometry | None = None) -> BoardReading:
    """The board's FEN placement (python-chess `board_fen()` form) from the perceived pieces."""
    g = board or BoardGeometry()
    b = chess.Board(None)
    squares: dict[str, str] = {}
    off, conflicts = [], []
    for p in pieces.pieces:
        name = g.square_of(p.xy, p.z)
        if name is None:
            off.append(p)
            continue
        if name in squares:
            conflicts.append(f"{name}: {squares[name]} and {p.type}")
            continue
        squares[name] = p.type
        b.set_piece_at(chess.parse_square(name), chess.Piece.from_symbol(_symbol(p.type)))
    return BoardReading(b.board_fen(), squares, tuple(off), pieces.unknown, tuple(conflicts))


@dataclass(frozen=True)
class SlotReading:
    """What stands in each slot (None: empty), pieces in no slot, unknown blobs, double-occupied slots."""

    contents: dict[str, str | None]
    outside: tuple[Piece, ...]
    unknown: tuple[UnknownObject, ...]
    conflicts: tuple[str, ...]

    def filled(self) -> dict[str, str]:
        """Only the occupied slots: slot name -> class."""
        return {k: v for k, v in self.contents.items() if v is not None}


def slot_of(xy: Sequence[float], z: float, slots: Sequence[Slot], z_tol: float = 0.008) -> int | None:
    """Index of the slot whose inner area holds the point and whose surface the piece stands on."""
    for k, s in enumerate(slots):
        if (abs(xy[0] - s.pos[0]) <= s.size[0] / 2 and abs(xy[1] - s.pos[1]) <= s.size[1] / 2
                and abs(z - s.pos[2]) <= z_tol):
            return k
    return None


def read_slots(pieces: Pieces, slots: Sequence[Slot]) -> SlotReading:
    """Slot name -> perceived class for every slot (packing and conveyor trays, or chess target squares)."""
    contents: dict[str, str | None] = {s.name: None for s in slots}
    outside, conflicts = [], []
    for p in pieces.pieces:
        k = slot_of(p.xy, p.z, slots)
        if k is None:
            outside.append(p)
            continue
        name = slots[k].name
        if contents[name] is not None:
            conflicts.append(f"{name}: {contents[name]} and {p.type}")
            continue
        contents[name] = p.type
    return SlotReading(contents, tuple(outside), pieces.unknown, tuple(conflicts))


@dataclass(frozen=True)
class PerceivedProblem:
    """A problem built from perception, with the pieces that became its items (in item order)."""

    problem: Problem
    items: tuple[Piece, ...]
    slot_indices: tuple[int, ...]  # placeholder k is spec.slots[slot_indices[k]]
    already_placed: tuple[str, ...]  # slots that already hold an object of their type (left out)


Selector = Callable[[Any, list[tuple[float, float]], list[str]], list[int]]


def problem_from_pieces(spec: SceneSpec, pieces: Pieces, section: int = 0, skip_placed: bool = True,
                        region: tuple[tuple[float, float], tuple[float, float]] | None = None,
                        select: Selector | None = None) -> PerceivedProblem:
    """The problem for a plan: perceived pieces are the items, free slots the placeholders.

    Pieces already standing in a slot of their type (and those slots) are left out when `skip_placed`;
    `region` ((x0, x1), (y0, y1)) keeps only pieces inside it (the conveyor's pick window; unknown
    blobs farther than 3 cm outside it are ignored). `select(spec, item_xy, item_types) -> indices` picks
    the items to move when there are more than slots (e.g. `arrange.scenes.chess.select_needed` for a
    partial target with the whole set scattered). Raises PerceptionError naming the cause when a
    plan cannot be made: unknown objects, a type the scene does not have, or more pieces of a type
    than free slots for it.
    """
    if region is None:
        pieces.require_known()
    else:  # only blobs in (or at the edge of) the region can stop this plan; upstream ones are the next section's
        m = 0.03
        inside = tuple(u for u in pieces.unknown if region[0][0] - m <= u.xy[0] <= region[0][1] + m
                       and region[1][0] - m <= u.xy[1] <= region[1][1] + m)
        Pieces(pieces.pieces, inside).require_known()
    slots = list(spec.slots)
    placed_slots: set[int] = set()
    items: list[Piece] = []
    for p in pieces.pieces:
        if p.type not in spec.kinds:
            raise PerceptionError(f"cannot plan: perceived a {p.type!r} at ({p.xy[0]:.3f}, {p.xy[1]:.3f}) m, "
                                  f"but scene {spec.name!r} has only {sorted(spec.kinds)}")
        k = slot_of(p.xy, p.z, slots)
        if skip_placed and k is not None and slots[k].type == p.type and k not in placed_slots:
            placed_slots.add(k)
            continue
        if region is not None and not (region[0][0] <= p.xy[0] <= region[0][1]
                                       and region[1][0] <= p.xy[1] <= region[1][1]):
            continue
        items.append(p)
    free = [k for k in range(len(slots)) if k not in placed_slots]
    if select is not None and items:
        keep = select(spec, [p.xy for p in items], [p.type for p in items])
        items = [items[k] for k in sorted(set(keep))]
    need = Counter(p.type for p in items)
    have = Counter(slots[k].type for k in free)
    short = {t: (n, have.get(t, 0)) for t, n in need.items() if n > have.get(t, 0)}
    if short:
        what = ", ".join(f"{n} x {t} but {h} free slot(s)" for t, (n, h) in sorted(short.items()))
        raise PerceptionError(f"cannot plan: more pieces than free slots ({what})")
    if not items:
        raise PerceptionError("cannot plan: perception found no object to move")
    prob = spec.problem([p.xy for p in items], [p.type for p in items], [section] * len(items),
                        slot_indices=free)
    return PerceivedProblem(prob, tuple(items), tuple(free), tuple(slots[k].name for k in sorted(placed_slots)))


def match_report(pieces: Pieces, truth_xy: Sequence[Sequence[float]], truth_types: Sequence[str],
                 radius: float = 0.02) -> dict[str, Any]:
    """Compare perceived pieces with given positions and types (for tests and verification only)."""
    errs, wrong, missed = [], [], []
    used: set[int] = set()
    allp = list(pieces.pieces)
    for i, (xy, t) in enumerate(zip(truth_xy, truth_types, strict=True)):
        best, bd = None, radius
        for j, p in enumerate(allp):
            dd = math.hypot(p.xy[0] - xy[0], p.xy[1] - xy[1])
            if j not in used and dd <= bd:
                best, bd = j, dd
        if best is None:
            missed.append(i)
            continue
        used.add(best)
        errs.append(bd)
        if allp[best].type != t:
            wrong.append((i, t, allp[best].type))
    return {"errors": errs, "wrong": wrong, "missed": missed, "extra": len(allp) - len(used)}
