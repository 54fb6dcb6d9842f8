"""The run's memory of typed readings: which untyped blobs it types, and when it forgets."""

from __future__ import annotations

from dataclasses import replace

from arrange.perceived import Lying, Piece, Pieces, UnknownObject
from arrange.recall import RECALL_DISTANCE, Seen, recall, remember, set_down
from arrange.scenes.spec import Slot


def _piece(t: str, x: float, y: float, px: float) -> Piece:
    return Piece(t, (x, y), 0.004, 0.03, 1.0, (px, 0.0))


def _blob(x: float, y: float, guess: str = "yellow_cross", **kw: object) -> UnknownObject:
    return UnknownObject((x, y), 0.004, 0.03, (9.0, 9.0), "unlike every calibrated type (distance 7.8)", guess, 0.4,
                         **kw)  # type: ignore[arg-type]


def _never(_: Seen) -> bool:
    return False


def test_a_blob_where_an_object_of_its_guess_stood_is_that_object() -> None:
    """Read typed, then untyped 4.5 mm away (left leaning): planned as the cross, with its yaw and height; the
    typed objects and the other blobs pass through."""
    first = Pieces((_piece("yellow_cross", 0.216, 0.342, 1.0), _piece("red_cube", 0.316, 0.342, 2.0)))
    memory = remember((), first, {(1.0, 0.0): 0.15}, _never)
    later = Pieces((_piece("red_cube", 0.316, 0.342, 2.0),), (_blob(0.2115, 0.342), _blob(0.5, 0.5)))
    memory = remember(memory, later, {}, _never)
    out, found = recall(memory, later)
    assert [(u.xy, s.type, s.yaw) for u, s in found] == [((0.2115, 0.342), "yellow_cross", 0.15)]
    assert [p.type for p in out.pieces] == ["red_cube", "yellow_cross"] and out.pieces[1].xy == (0.2115, 0.342)
    assert out.pieces[1].height == 0.03 and out.pieces[1].pixel == (9.0, 9.0)
    assert [u.xy for u in out.unknown] == [(0.5, 0.5)]


def test_what_memory_does_not_type() -> None:
    """Another guess, too far (a fallen object's top view moves more), only partly seen, on its head, or a typed
    object standing there now: the blob stays unknown."""
    memory = remember((), Pieces((_piece("yellow_cross", 0.2, 0.3, 1.0),)), {}, _never)
    for blob in (_blob(0.2, 0.3, guess="red_cube"), _blob(0.2 + RECALL_DISTANCE + 0.001, 0.3),
                 _blob(0.2, 0.3, partial=True), _blob(0.2, 0.3, upside_down=True)):
        out, found = recall(memory, Pieces((), (blob,)))
        assert not found and out.unknown == (blob,)
    now = Pieces((_piece("red_cube", 0.203, 0.3, 2.0),), (_blob(0.2, 0.3),))
    assert not recall(memory, now)[1]


def test_memory_forgets_a_spot_seen_empty_or_taken_and_keeps_one_out_of_view() -> None:
    """An entry goes when its spot is seen with nothing there or with a typed object; it stays while the arm
    hides the spot, and while an untyped blob stands there."""
    memory = remember((), Pieces((_piece("yellow_cross", 0.2, 0.3, 1.0),)), {}, _never)
    assert remember(memory, Pieces(()), {}, _never) == ()
    hidden = remember(memory, Pieces(()), {}, lambda s: True)
    assert [s.type for s in hidden] == ["yellow_cross"]
    assert [s.type for s in remember(hidden, Pieces((), (_blob(0.201, 0.3),)), {}, _never)] == ["yellow_cross"]
    taken = remember(hidden, Pieces((_piece("red_cube", 0.2, 0.3, 2.0),)), {}, lambda s: True)
    assert [s.type for s in taken] == ["red_cube"]


def _compartment(name: str, x: float, y: float) -> Slot:
    return Slot(name, "red_cube", (x, y, 0.004), (0.044, 0.044))


def test_an_object_the_arm_set_down_is_that_object_anywhere_in_its_compartment() -> None:
    """Set down in a compartment, read there, then pushed onto its wall by the next pick (its top view 9 mm off,
    beyond RECALL_DISTANCE): the blob is the cube, at the blob's place, with the yaw the wrist left it at."""
    cube = _piece("red_cube", 0.5, 0.6, 1.0)
    box = _compartment("red_cube_7", 0.316, 0.392)
    memory = remember((), Pieces((cube,)), {(1.0, 0.0): 0.2}, _never)
    memory = set_down(memory, cube, box, 0.7)
    assert [(s.xy, s.slot, s.yaw) for s in memory] == [((0.316, 0.392), box, 0.7)]
    assert memory[0].piece.z == 0.004
    memory = remember(memory, Pieces((_piece("red_cube", 0.317, 0.392, 2.0),)), {(2.0, 0.0): 0.71}, _never)
    assert [(s.slot, s.yaw) for s in memory] == [(box, 0.71)]  # read there, it keeps its compartment
    pushed = Pieces((), (_blob(0.307, 0.390, guess="red_cube"),))
    memory = remember(memory, pushed, {}, _never)
    out, found = recall(memory, pushed)
    assert [(u.xy, s.slot) for u, s in found] == [((0.307, 0.390), box)] and out.pieces[0].type == "red_cube"


def test_what_a_set_down_does_not_type() -> None:
    """A blob outside the compartment, of another guess, beside a typed object in it, or read lying where it was
    not read typed since it was set down (stood up, not put back) stays unknown; an object the arm took from its
    compartment leaves no entry there."""
    cube = _piece("red_cube", 0.5, 0.6, 1.0)
    box = _compartment("red_cube_7", 0.316, 0.392)
    memory = set_down((), cube, box, None)
    lying = Lying((0.300, 0.392), (1.0, 0.0), 0.044, 0.044)
    read = remember(memory, Pieces((_piece("red_cube", 0.316, 0.392, 2.0),)), {}, _never)
    assert recall(read, Pieces((), (_blob(0.318, 0.391, guess="red_cube", lying=lying),)))[1]  # it leans there
    for now in (Pieces((), (_blob(0.316 + 0.023, 0.392, guess="red_cube"),)),
                Pieces((), (_blob(0.307, 0.390),)),
                Pieces((), (_blob(0.318, 0.391, guess="red_cube", lying=lying),)),  # fell off the fingers
                Pieces((), (_blob(0.307, 0.390, guess="red_cube", lying=lying),)),
                Pieces((_piece("red_cube", 0.325, 0.400, 3.0),), (_blob(0.307, 0.390, guess="red_cube"),))):
        assert not recall(memory, now)[1]
    moved = set_down(memory, replace(memory[0].piece, pixel=(4.0, 0.0)), _compartment("red_cube_2", 0.316, 0.342),
                     None)
    assert [s.slot.name for s in moved if s.slot is not None] == ["red_cube_2"]
