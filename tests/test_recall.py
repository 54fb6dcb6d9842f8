"""The run's memory of typed readings: which untyped blobs it types, and when it forgets."""

from __future__ import annotations

from arrange.perceived import Piece, Pieces, UnknownObject
from arrange.recall import RECALL_DISTANCE, Seen, recall, remember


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
