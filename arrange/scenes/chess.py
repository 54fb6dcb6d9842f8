"""The chess scene: pieces scattered beside the board; the target is a FEN placement; its task.

The board's geometry is `arrange.scenes.board`. One slot per occupied target square, named like "e1" and
typed like "wk" ("w"/"b" + k q r b n p). Only the pieces the target needs are scattered, unless
`Config.scatter_all` asks for the whole set.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import chess as pychess
import numpy as np

from arrange.perceived import Piece, Pieces, UnknownObject
from arrange.problem import ANY_TYPE
from arrange.scenes import kinds as K
from arrange.scenes.board import BOARD, BoardGeometry
from arrange.scenes.common import check_range, in_slot, scatter, seed_label, slot_of
from arrange.scenes.problems import PerceivedProblem, problem_from_pieces, rearrangement_from_pieces
from arrange.scenes.rig import BOARD_PICK_COST, MIN_REACH, PICK_COST
from arrange.scenes.spec import Fixture, ObjectPose, SceneObject, SceneSpec, Slot
from arrange.scenes.task import Reading, Selector, Stage

if TYPE_CHECKING:
    from arrange.runs import DemoConfig

START_FEN = pychess.STARTING_BOARD_FEN  # "rnbqkbnr/pppppppp/8/8/8/8/PPPPPPPP/RNBQKBNR"
EMPTY_FEN = "8/8/8/8/8/8/8/8"
NAMED_PLACEMENTS = {"start": START_FEN, "empty": EMPTY_FEN}  # names a placement may be given by
SET_COUNTS = {"k": 1, "q": 1, "r": 2, "b": 2, "n": 2, "p": 8}  # pieces per side in our set
PIECE_ORDER = ("k", "q", "r", "b", "n", "p")
BOARD_HALF = 4 * K.SQUARE  # the board spans +-0.2 m in y

_STATUS_NAMES = {
    pychess.STATUS_EMPTY_BOARD: "the board is empty",
    pychess.STATUS_MISSING_KING: "a king is missing",
    pychess.STATUS_TOO_MANY_KINGS: "too many kings",
    pychess.STATUS_PAWNS_ON_BACKRANK: "pawns on the first or last rank",
    pychess.STATUS_OPPOSITE_CHECK: "the side not to move is in check",
    pychess.STATUS_IMPOSSIBLE_CHECK: "impossible check",
    pychess.STATUS_TOO_MUCH_MATERIAL: "too much material",
    pychess.STATUS_INVALID_CASTLING_RIGHTS: "invalid castling rights",
    pychess.STATUS_INVALID_EP_SQUARE: "invalid en passant square",
}


@dataclass(frozen=True)
class Config:
    """Chess scene settings: target placement, and either a start placement (the pieces stand on their
    squares, the rest of the set in storage) or where the pieces are scattered (m)."""

    target_fen: str = START_FEN
    from_fen: str = ""  # start placement (FEN or its first field); "" scatters the pieces beside the board
    scatter_all: bool = False  # scatter the whole 32-piece set, not only the pieces the target needs
    occupancy: bool = False  # plan with every piece where it stands: every square a slot, a storage area, the
    # pieces scattered beyond it
    r_min: float = 0.25  # distance from the arm base
    r_max: float = 0.75
    x_min: float = 0.15
    y_min: float = 0.22  # |y| of a piece centre, beside the board
    board_clearance: float = 0.005  # gap between a piece's foot and the board's side edge
    min_dist: float = 0.065  # centre to centre, so that open fingers fit between pieces
    random_yaw: bool = True

    def __post_init__(self) -> None:
        c = "chess.Config"
        check_range(c, "r_min", self.r_min, 0.15, 0.85)
        check_range(c, "r_max", self.r_max, self.r_min, 0.9)
        check_range(c, "x_min", self.x_min, -0.5, 0.8)
        check_range(c, "y_min", self.y_min, BOARD_HALF, 0.8)
        check_range(c, "board_clearance", self.board_clearance, 0.0, 0.1)
        check_range(c, "min_dist", self.min_dist, 0.04, 0.2)
        parse_target(self.target_fen, allow_empty=bool(self.from_fen))  # raises ValueError naming the FEN
        if self.from_fen:
            parse_target(self.from_fen, "from_fen", allow_empty=True)


def parse_target(fen: str, field: str = "target_fen", allow_empty: bool = False) -> dict[str, str]:
    """The {square name: piece type} of a FEN (full FEN or its placement field, or a name of
    `NAMED_PLACEMENTS`: "start", "empty"); `field` names it in errors.

    The placement must be legal for White or Black to move, and use no more pieces of a kind
    than the set has (1 king, 1 queen, 2 rooks, 2 bishops, 2 knights, 8 pawns per side). With `allow_empty`
    the empty board is accepted too (a rearrangement may start or end with every piece in storage).
    """
    if not isinstance(fen, str) or not fen.strip():
        raise ValueError(f"{field}: expected a FEN string, got {fen!r}")
    given = NAMED_PLACEMENTS.get(fen.strip().lower(), fen.strip())
    fields = given.split()
    try:
        boards = [pychess.Board(given)] if len(fields) > 1 else [
            pychess.Board(f"{fields[0]} {side} - - 0 1") for side in ("w", "b")
        ]
    except ValueError as e:
        raise ValueError(f"{field}: {fen!r} is not a FEN: {e}") from None
    if allow_empty and not boards[0].piece_map():
        return {}
    statuses = [b.status() for b in boards]
    if all(s != pychess.STATUS_VALID for s in statuses):
        bad = min(statuses, key=lambda s: bin(int(s)).count("1"))
        why = ", ".join(text for flag, text in _STATUS_NAMES.items() if bad & flag) or f"status {int(bad)}"
        if bad & pychess.STATUS_EMPTY_BOARD:
            why += " (an empty board may be the start of a rearrangement, or its target from a start position)"
        raise ValueError(f"{field}: {fen!r} is not a legal placement: {why}")
    board = boards[0]
    target: dict[str, str] = {}
    for sq in pychess.SQUARES:
        piece = board.piece_at(sq)
        if piece is not None:
            target[pychess.square_name(sq)] = piece_type(piece)
    counts = Counter(target.values())
    for t, n in sorted(counts.items()):
        have = SET_COUNTS[t[1]]
        if n > have:
            raise ValueError(
                f"{field}: {fen!r} needs {n} {K.PIECE_NAMES[t[1]]}s of one colour ({t}) but the set has {have}"
            )
    return target


def square_center(name: str) -> tuple[float, float, float]:
    """World position of the centre of a square's top, e.g. "a1" -> (0.30, -0.175, 0.01)."""
    return BOARD.center(name)


# The storage area beside the board (captured pieces, the surplus of the set): per colour two rows of eight
# spots on the colour's own side, White at -y beside rank 1, Black at +y beside rank 8, 5.5 cm apart.
STORAGE_PITCH = 0.055
STORAGE_X0 = 0.30
STORAGE_ROWS_Y = (0.255, 0.31)  # |y| of the two rows, nearest the board first


def storage_slots() -> tuple[Slot, ...]:
    """The 32 storage spots: "sw0".."sw15" (White, -y) then "sb0".."sb15" (Black, +y), row by row from the
    board outwards, along x from the arm outwards; each takes any piece (type "*")."""
    out = []
    for side, sign in (("w", -1.0), ("b", 1.0)):
        for row, y in enumerate(STORAGE_ROWS_Y):
            for k in range(8):
                out.append(Slot(f"s{side}{8 * row + k}", ANY_TYPE, (STORAGE_X0 + STORAGE_PITCH * k, sign * y, 0.0),
                                (STORAGE_PITCH, STORAGE_PITCH)))
    return tuple(out)


def slots_for(target: dict[str, str]) -> tuple[Slot, ...]:
    """One slot per target square, in square order a1, b1, ..., h8."""
    return tuple(Slot(name, t, square_center(name), (K.SQUARE, K.SQUARE)) for name, t in target.items())


def piece_list(target: dict[str, str], scatter_all: bool) -> list[str]:
    """The piece types to scatter: per side king, queen, rooks, bishops, knights, pawns."""
    counts = Counter(target.values())
    out = []
    for side in ("w", "b"):
        for letter in PIECE_ORDER:
            t = side + letter
            out += [t] * (SET_COUNTS[letter] if scatter_all else counts[t])
    return out


def sample(rng: np.random.Generator, config: Config | None = None) -> SceneSpec:
    """Scatter the pieces (positions drawn from `rng` only) and list the target squares as slots; with a
    start placement (`from_fen`), stand its pieces on their squares and the rest of the set in storage."""
    cfg = config or Config()
    if cfg.from_fen:
        return _sample_from_position(rng, cfg)
    target = parse_target(cfg.target_fen)
    types = piece_list(target, cfg.scatter_all)
    kinds = dict(K.CHESS_KINDS)
    order = rng.permutation(len(types))  # mixes white and black pieces over both sides of the board
    radii = [kinds[types[k]].base_width / 2 for k in order]
    edge = BOARD_HALF + cfg.board_clearance

    y_min = max(cfg.y_min, STORAGE_ROWS_Y[-1] + STORAGE_PITCH) if cfg.occupancy else cfg.y_min

    def inside(x: float, y: float, r: float) -> bool:
        d = math.hypot(x, y)
        return cfg.r_min <= d <= cfg.r_max and x >= cfg.x_min and abs(y) >= max(y_min, edge + r)

    pts = scatter(rng, radii, (cfg.x_min, cfg.r_max, -cfg.r_max, cfg.r_max), inside, cfg.min_dist,
                  "chess.Config (pieces beside the board)")
    pos: list[tuple[float, float]] = [(0.0, 0.0)] * len(types)
    for k, p in zip(order, pts, strict=True):
        pos[int(k)] = p
    yaws = rng.uniform(-math.pi, math.pi, len(types)) if cfg.random_yaw else np.zeros(len(types))
    objects = tuple(SceneObject(t, (x, y, 0.0), float(a)) for t, (x, y), a in zip(types, pos, yaws, strict=True))
    board_fen = pychess.Board(f"{_placement(cfg.target_fen)} w - - 0 1").board_fen()
    return SceneSpec(
        name="chess",
        objects=objects,
        slots=rearrangement_slots(target) if cfg.occupancy else slots_for(target),
        kinds=kinds,
        seed=seed_label(rng),
        fixtures=(Fixture("board", "board.urdf", (K.BOARD_ORIGIN[0], K.BOARD_ORIGIN[1], 0.0)),),
        target=board_fen,
        extras={"occupancy": True} if cfg.occupancy else {},
    )


def _placement(fen: str) -> str:
    return fen.strip().split()[0]


# --- starting from a position: the pieces on their squares, the rest of the set in storage --------------

PLACE_JITTER = 0.002  # m, how far a piece stands off its square's or spot's centre (drawn per piece)


def rearrangement_slots(target: dict[str, str]) -> tuple[Slot, ...]:
    """Every square (a target square takes its piece and must end full; any other square is a buffer that must
    end empty), then the 32 storage spots (any piece; surplus pieces end there)."""
    squares = tuple(Slot(name, target[name], BOARD.center(name), (K.SQUARE, K.SQUARE), fill=True) if name in target
                    else Slot(name, ANY_TYPE, BOARD.center(name), (K.SQUARE, K.SQUARE), keep_empty=True)
                    for name in BOARD.names())
    return squares + storage_slots()


def storage_plan(start: dict[str, str]) -> list[tuple[str, Slot]]:
    """Where the pieces of the set that are not on the board stand: per colour, king to pawns, on that colour's
    storage spots in order."""
    spots = {side: [s for s in storage_slots() if s.name.startswith(f"s{side}")] for side in "wb"}
    left = Counter(start.values())
    out = []
    for side in "wb":
        k = 0
        for letter in PIECE_ORDER:
            t = side + letter
            for _ in range(SET_COUNTS[letter] - left[t]):
                out.append((t, spots[side][k]))
                k += 1
    return out


def _sample_from_position(rng: np.random.Generator, cfg: Config) -> SceneSpec:
    start = parse_target(cfg.from_fen, "from_fen", allow_empty=True)
    target = parse_target(cfg.target_fen, allow_empty=True)
    kinds = dict(K.CHESS_KINDS)
    placed = [(t, BOARD.center(sq)) for sq, t in start.items()]
    placed += [(t, spot.pos) for t, spot in storage_plan(start)]
    jitter = rng.uniform(-PLACE_JITTER, PLACE_JITTER, (len(placed), 2))
    yaws = rng.uniform(-math.pi, math.pi, len(placed)) if cfg.random_yaw else np.zeros(len(placed))
    objects = tuple(SceneObject(t, (p[0] + float(dx), p[1] + float(dy), p[2]), float(a))
                    for (t, p), (dx, dy), a in zip(placed, jitter, yaws, strict=True))
    return SceneSpec(
        name="chess",
        objects=objects,
        slots=rearrangement_slots(target),
        kinds=kinds,
        seed=seed_label(rng),
        fixtures=(Fixture("board", "board.urdf", (K.BOARD_ORIGIN[0], K.BOARD_ORIGIN[1], 0.0)),),
        target=placement_of(target),
        extras={"from": placement_of(start), "occupancy": True},
    )


_PGN_RESULTS = ("1-0", "0-1", "1/2-1/2", "*")


def _movetext(text: str) -> tuple[list[str], bool]:
    """The move tokens of the first game of a PGN text: headers, comments, variations, NAGs, move numbers and
    annotation marks left out; stops at the game's result or at the next game's headers. Also whether the
    game's result closed them."""
    import re

    lines, seen_moves = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("[") and not line.lstrip().startswith("[%"):
            if seen_moves:
                break  # the next game's headers
            continue
        if line.strip():
            seen_moves = True
        lines.append(line.split(";", 1)[0])
    body = re.sub(r"\{[^}]*\}", " ", " ".join(lines))
    while True:  # nested variations, innermost first
        shorter = re.sub(r"\([^()]*\)", " ", body)
        if shorter == body:
            break
        body = shorter
    tokens: list[str] = []
    for tok in body.split():
        if tok in _PGN_RESULTS:
            return tokens, True
        tok = re.sub(r"^\d+\.+", "", tok)  # "12.", "12...", or "12.e4" glued
        tok = tok.rstrip("!?")
        if tok and not tok.startswith("$"):
            tokens.append(tok)
    return tokens, False


def position_of_pgn(text: str, source: str = "PGN") -> str:
    """The FEN placement at the end of the first game of a PGN text (from the standard start, or from its
    FEN header; a game of no moves ends where it starts); ValueError naming the move, by its number, that does
    not parse or is not legal there."""
    import re

    fen = re.search(r'^\s*\[FEN\s+"([^"]*)"\]', text, flags=re.MULTILINE)
    try:
        board = pychess.Board(fen.group(1)) if fen else pychess.Board()
    except ValueError as e:
        raise ValueError(f"{source}: its FEN header is not a FEN: {e}") from None
    tokens, ended = _movetext(text)
    if not tokens and not ended:  # a game of no moves still ends with its result ("*"): its start position
        raise ValueError(f"{source}: no moves found (expected a game in PGN: numbered moves like '1. e4 e5')")
    for tok in tokens:
        label = f"{board.fullmove_number}{'.' if board.turn == pychess.WHITE else '...'} {tok}"
        try:
            move = board.parse_san(tok)
        except ValueError:
            why = "is not legal in that position" if re.fullmatch(
                r"([KQRBN]?[a-h]?[1-8]?x?[a-h][1-8](=[QRBN])?|O-O(-O)?|0-0(-0)?)[+#]?", tok) else "does not parse"
            raise ValueError(f"{source}: move {label} {why}") from None
        board.push(move)
    return board.board_fen()


def piece_type(piece: pychess.Piece) -> str:
    """Our type name of a python-chess piece: colour letter + piece letter, e.g. "wk", "bp"."""
    return ("w" if piece.color == pychess.WHITE else "b") + piece.symbol().lower()


def _symbol(piece_type: str) -> str:
    """FEN letter of a chess type: "wk" -> "K", "bp" -> "p"."""
    return piece_type[1].upper() if piece_type[0] == "w" else piece_type[1]


def squares_of(placement: str) -> dict[str, str]:
    """Square name -> piece type of a FEN placement."""
    board = pychess.BaseBoard(placement)
    return {pychess.square_name(sq): piece_type(pc) for sq, pc in board.piece_map().items()}


def placement_of(squares: dict[str, str]) -> str:
    """The FEN placement of square name -> piece type."""
    board = pychess.BaseBoard.empty()
    for name, t in squares.items():
        board.set_piece_at(pychess.parse_square(name), pychess.Piece.from_symbol(_symbol(t)))
    return board.board_fen()


def board_differences(target: str, found: str) -> tuple[str, ...]:
    """Square by square, where a placement differs from the target ("e2: want wp, found nothing")."""
    want, have = squares_of(target), squares_of(found)
    out = []
    for name in sorted(set(want) | set(have), key=lambda n: (n[1], n[0])):
        a, b = want.get(name), have.get(name)
        if a != b:
            out.append(f"{name}: want {a or 'empty'}, found {b or 'nothing'}")
    return tuple(out)


@dataclass(frozen=True)
class BoardReading:
    """What stands on the board: its placement, pieces beside it, unknown blobs over it, doubly read squares."""

    placement: str
    squares: dict[str, str]
    off_board: tuple[Piece, ...]
    unknown_on_board: tuple[UnknownObject, ...]
    conflicts: tuple[str, ...]


def read_board(pieces: Pieces, board: BoardGeometry = BOARD) -> BoardReading:
    """The board as perception sees it: a piece counts on the square under its base centre when it stands on the
    board's top; a second piece read on one square is a conflict (the placement keeps the first)."""
    squares: dict[str, str] = {}
    off, conflicts = [], []
    for p in pieces.pieces:
        name = board.square_of(p.xy, p.z)
        if name is None:
            off.append(p)
        elif name in squares:
            conflicts.append(f"{name}: {squares[name]} and {p.type}")
        else:
            squares[name] = p.type
    unknown = tuple(u for u in pieces.unknown if board.contains(u.xy))
    return BoardReading(placement_of(squares), squares, tuple(off), unknown, tuple(conflicts))


def board_truth(spec: SceneSpec, poses: Sequence[ObjectPose], board: BoardGeometry = BOARD,
                z_tol: float = 0.01, extra: Sequence[tuple[str, ObjectPose]] = ()) -> str:
    """The FEN placement of the pieces standing upright on the board (true poses, spec order, then `extra`
    objects not in the spec); of two pieces on one square the later wins (a placement cannot show both)."""
    squares: dict[str, str] = {}
    for t, pose in [*((ob.type, p) for ob, p in zip(spec.objects, poses, strict=True)), *extra]:
        if _on_board(pose, board, z_tol):
            sq = board.square_of(pose.pos[:2])
            assert sq is not None
            squares[sq] = t
    return placement_of(squares)


def _on_board(pose: ObjectPose, board: BoardGeometry, z_tol: float = 0.01) -> bool:
    """Standing upright on a square of the board (true pose)."""
    return board.square_of(pose.pos[:2]) is not None and pose.upright and abs(pose.pos[2] - board.top) <= z_tol


@dataclass(frozen=True)
class ChessTask:
    """Set up a FEN placement on the board: one slot per target square; surplus pieces are left where they are."""

    spec: SceneSpec
    board: BoardGeometry = BOARD

    def target(self) -> str:
        return self.spec.target

    def needed_moves(self) -> int:
        return len(self.spec.slots)

    def stages(self) -> tuple[Stage, ...]:
        return (Stage(0),)

    def by_section(self) -> bool:
        return False

    def selector(self, pieces: Pieces, slots: Sequence[Slot]) -> Selector | None:
        """Per type as many items as there are free target squares of that type, nearest to those squares first
        (a square already holding its piece is not free); with only the needed pieces scattered this keeps all."""
        slots = list(slots)
        taken: set[int] = set()
        for p in pieces.pieces:
            k = slot_of(p.xy, p.z, slots)
            if k is not None and slots[k].type == p.type and k not in taken:
                taken.add(k)
        free_by_type: dict[str, list[tuple[float, float]]] = {}
        for k, s in enumerate(slots):
            if k not in taken:
                free_by_type.setdefault(s.type, []).append((s.pos[0], s.pos[1]))

        def select(item_xy: list[tuple[float, float]], item_types: list[str]) -> list[int]:
            keep: list[int] = []
            for t in sorted(set(item_types)):
                squares = free_by_type.get(t, [])
                if not squares:
                    continue
                idx = [k for k, u in enumerate(item_types) if u == t]
                idx.sort(key=lambda k: (min(math.hypot(item_xy[k][0] - x, item_xy[k][1] - y) for x, y in squares), k))
                keep += idx[: len(squares)]
            return sorted(keep)

        return select

    def plan_problem(self, pieces: Pieces, spec: SceneSpec, stage: Stage) -> PerceivedProblem:
        return problem_from_pieces(spec, pieces, section=stage.section, region=stage.region,
                                   select=self.selector(pieces, spec.slots))

    def unsettled(self, pieces: Pieces) -> tuple[tuple[Piece, str], ...]:
        return ()  # a piece's top is not flat: its slope tells no lean

    def read(self, pieces: Pieces) -> Reading:
        rb = read_board(pieces, self.board)
        probs = list(board_differences(self.spec.target, rb.placement))
        probs += [f"square {c} holds two pieces" for c in rb.conflicts]
        probs += [f"unknown object on the board at ({u.xy[0]:.3f}, {u.xy[1]:.3f})" for u in rb.unknown_on_board]
        return Reading(rb.placement, not probs, tuple(probs))

    def read_truth(self, poses: Sequence[ObjectPose], extra: Sequence[tuple[str, ObjectPose]] = ()) -> Reading:
        placement = board_truth(self.spec, poses, self.board, extra=extra)
        probs = board_differences(self.spec.target, placement)
        return Reading(placement, not probs, probs)


def demo_config(cfg: DemoConfig) -> Config:
    """The scene settings of a demo run: its target and whether the whole set is scattered."""
    return Config(target_fen=cfg.target, from_fen=cfg.from_position, scatter_all=cfg.scatter_all,
                  occupancy=cfg.occupancy or bool(cfg.faults), r_min=MIN_REACH)


def _storage(spec: SceneSpec) -> list[Slot]:
    """The storage spots of a rearrangement scene: spots any piece may end on that are not squares."""
    return [s for s in spec.slots if s.type == ANY_TYPE and not s.keep_empty]


def _set_problems(counts: Counter[str]) -> list[str]:
    """Pieces of the set that are not accounted for, one line per kind (more than the set has is no problem:
    an extra piece put down in the scene ends in storage)."""
    out = []
    for side, word in (("w", "white"), ("b", "black")):
        for letter in PIECE_ORDER:
            t = side + letter
            n, have = SET_COUNTS[letter], counts.get(t, 0)
            if have < n:
                out.append(f"missing: {n - have} {word} {K.PIECE_NAMES[letter]}(s) ({t}) neither on the board "
                           "nor in storage")
    return out


@dataclass(frozen=True)
class ChessRearrangeTask(ChessTask):
    """From a start placement (pieces on their squares, the rest of the set in storage) to the target: every
    target square holds its piece, every other square is empty, every piece of the set is on the board or in
    storage. Squares the target leaves empty may serve as buffers for a while."""

    def needed_moves(self) -> int:
        if "from" not in self.spec.extras:  # scattered: every piece the target needs moves once
            return len(squares_of(self.spec.target))
        start, want = squares_of(self.spec.extras["from"]), squares_of(self.spec.target)
        arrive = sum(start.get(sq) != t for sq, t in want.items())
        leave = sum(want.get(sq) != t for sq, t in start.items())
        return max(arrive, leave)

    def selector(self, pieces: Pieces, slots: Sequence[Slot]) -> Selector | None:
        return None

    def plan_problem(self, pieces: Pieces, spec: SceneSpec, stage: Stage) -> PerceivedProblem:
        # from a position the moves are the board's short ones, timed by their own fit (scenes.rig)
        pick_cost = BOARD_PICK_COST if "from" in spec.extras else PICK_COST
        return rearrangement_from_pieces(spec, pieces, pick_cost=pick_cost, region=stage.region)

    def read(self, pieces: Pieces) -> Reading:
        base = super().read(pieces)
        storage = _storage(self.spec)
        counts: Counter[str] = Counter()
        probs = list(base.problems)
        for p in pieces.pieces:
            if self.board.square_of(p.xy, p.z) is not None or slot_of(p.xy, p.z, storage) is not None:
                counts[p.type] += 1
            else:
                probs.append(f"{p.type} at ({p.xy[0]:.3f}, {p.xy[1]:.3f}) neither on a square nor in storage")
        probs += [f"unknown object at ({u.xy[0]:.3f}, {u.xy[1]:.3f}): {u.reason}" for u in pieces.unknown
                  if not self.board.contains(u.xy)]
        probs += _set_problems(counts)
        return Reading(base.state, not probs, tuple(probs))

    def read_truth(self, poses: Sequence[ObjectPose], extra: Sequence[tuple[str, ObjectPose]] = ()) -> Reading:
        base = super().read_truth(poses, extra)
        storage = _storage(self.spec)
        probs = list(base.problems)
        counts: Counter[str] = Counter()
        for t, pose in [*((ob.type, p) for ob, p in zip(self.spec.objects, poses, strict=True)), *extra]:
            if _on_board(pose, self.board) or any(in_slot(pose, s) for s in storage):
                counts[t] += 1
            else:
                probs.append(f"{t} at ({pose.pos[0]:.3f}, {pose.pos[1]:.3f}, {pose.pos[2]:.3f}) neither on a "
                             f"square nor in storage{'' if pose.upright else ' (not upright)'}")
        probs += _set_problems(counts)
        return Reading(base.state, not probs, tuple(probs))


def task_for(spec: SceneSpec) -> ChessTask:
    """The chess task of a sampled scene: a rearrangement when it plans with every piece where it stands (it
    starts from a placement, or runs with faults), else a set-up."""
    return ChessRearrangeTask(spec) if spec.extras.get("occupancy") else ChessTask(spec)
