"""Final state against target: the perception verdict (from the rendered frame) and the ground-truth verdict.

Chess compares FEN placements (`chess.BaseBoard.board_fen()` form); packing and the conveyor compare
slot-to-class maps: every object must stand in a compartment of its class. The ground-truth side reads
the simulator's true poses (allowed here, and only here, outside sim/scenes/execute) so that a report
carries a check that does not trust our own perception.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import chess as pychess

from arrange.perception import Pieces, read_board, read_slots
from arrange.scenes.chess import board_fen_of
from arrange.scenes.common import object_poses, placement_errors, slot_contents
from arrange.scenes.spec import BuiltScene, SceneSpec

if TYPE_CHECKING:
    from arrange.sim.world import World

State = str | dict[str, str | None]  # FEN placement (chess) or slot name -> class (None: empty)


@dataclass(frozen=True)
class Reading:
    """A final state as read by one side, whether it is the target, and what differs (one line each)."""

    state: State
    correct: bool
    problems: tuple[str, ...] = ()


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


def target_of(spec: SceneSpec) -> State:
    """The target: the FEN placement for chess, the compartment -> class map otherwise."""
    if spec.name == "chess":
        return spec.target
    return {s.name: s.type for s in spec.slots}


def _squares(placement: str) -> dict[str, str]:
    board = pychess.BaseBoard(placement)
    out = {}
    for sq, piece in board.piece_map().items():
        out[pychess.square_name(sq)] = ("w" if piece.color == pychess.WHITE else "b") + piece.symbol().lower()
    return out


def board_differences(target: str, found: str) -> tuple[str, ...]:
    """Square by square, where a placement differs from the target ("e2: want wp, found nothing")."""
    want, have = _squares(target), _squares(found)
    out = []
    for name in sorted(set(want) | set(have), key=lambda n: (n[1], n[0])):
        a, b = want.get(name), have.get(name)
        if a != b:
            out.append(f"{name}: want {a or 'empty'}, found {b or 'nothing'}")
    return tuple(out)


def slot_differences(spec: SceneSpec, contents: dict[str, str | None]) -> tuple[str, ...]:
    """Compartments holding an object of another class, and classes with objects left unpacked."""
    types = {s.name: s.type for s in spec.slots}
    out = [f"{name}: takes {types[name]}, holds {t}" for name, t in contents.items()
           if t is not None and t != types[name]]
    want = Counter(ob.type for ob in spec.objects)
    have = Counter(t for name, t in contents.items() if t is not None and t == types[name])
    out += [f"{t}: {n - have[t]} of {n} not in a {t} compartment" for t, n in sorted(want.items()) if have[t] < n]
    return tuple(out)


def perceived_state(spec: SceneSpec, pieces: Pieces) -> Reading:
    """The final state as perception reads it from one frame (no simulator data)."""
    if spec.name == "chess":
        rb = read_board(pieces)
        probs = list(board_differences(spec.target, rb.placement))
        probs += [f"square {c} holds two pieces" for c in rb.conflicts]
        probs += [f"unknown object on the board at ({u.xy[0]:.3f}, {u.xy[1]:.3f})" for u in rb.unknown
                  if _on_board(u.xy)]
        return Reading(rb.placement, not probs, tuple(probs))
    rs = read_slots(pieces, spec.slots)
    probs = list(slot_differences(spec, rs.contents))
    probs += [f"{p.type} outside the tray at ({p.xy[0]:.3f}, {p.xy[1]:.3f})" for p in rs.outside]
    probs += [f"unknown object at ({u.xy[0]:.3f}, {u.xy[1]:.3f}): {u.reason}" for u in rs.unknown]
    probs += [f"compartment {c}" for c in rs.conflicts]
    return Reading(dict(rs.contents), not probs, tuple(probs))


def _on_board(xy: tuple[float, float]) -> bool:
    return 0.275 <= xy[0] <= 0.675 and -0.2 <= xy[1] <= 0.2


def ground_truth_state(world: World, built: BuiltScene) -> Reading:
    """The final state from the simulator's true poses (verification only)."""
    spec = built.spec
    if spec.name == "chess":
        placement = board_fen_of(spec, object_poses(world, built))
        probs = board_differences(spec.target, placement)
        return Reading(placement, not probs, probs)
    held = slot_contents(world, built)
    contents = {name: (None if k is None else spec.objects[k].type) for name, k in held.items()}
    probs = slot_differences(spec, contents)
    return Reading(contents, not probs, probs)


def verify(world: World, built: BuiltScene, pieces: Pieces) -> Verdict:
    """Both verdicts on the final state: perception's (from `pieces`) and ground truth's."""
    return Verdict(target_of(built.spec), perceived_state(built.spec, pieces), ground_truth_state(world, built))


def objects_final(world: World, built: BuiltScene) -> tuple[ObjectFinal, ...]:
    """Every object's true final pose and type, with the slot it stands in (ground truth)."""
    poses = object_poses(world, built)
    where = {k: name for name, k in slot_contents(world, built).items() if k is not None}
    return tuple(
        ObjectFinal(ob.type, (float(p.pos[0]), float(p.pos[1]), float(p.pos[2])), float(p.yaw), bool(p.upright),
                    where.get(k))
        for k, (ob, p) in enumerate(zip(built.spec.objects, poses, strict=True))
    )


def slot_errors(world: World, built: BuiltScene) -> dict[str, float]:
    """For each occupied slot the xy distance (m) from its centre to its object's base centre."""
    return {k: float(v) for k, v in placement_errors(world, built).items()}


def reading_to_json(r: Reading) -> dict[str, Any]:
    return {"state": r.state, "correct": r.correct, "problems": list(r.problems)}


def round_m(x: float, digits: int = 6) -> float | None:
    return round(float(x), digits) if math.isfinite(x) else None
