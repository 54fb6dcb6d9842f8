"""Pipeline parts: config checks, seed fan-out, yaw from the top cap, verdict texts, selection, frame stepping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arrange.camera import project
from arrange.perceived import Piece, Pieces
from arrange.perception.yaw import cap_yaw, yaw_offset
from arrange.pipeline import CLEAR_DISTANCE, clearing_slot, prepare
from arrange.record import _FrameWorld
from arrange.runs import DemoConfig, Seeds
from arrange.scenes import task_of
from arrange.scenes.chess import board_differences, square_center
from arrange.scenes.kinds import PACK_KINDS
from arrange.scenes.packing import slot_differences
from arrange.scenes.rig import overhead_camera
from arrange.scenes.spec import Slot


@pytest.mark.parametrize("kw,field", [
    ({"demo": "go"}, "demo"),
    ({"method": "simplex"}, "method"),
    ({"seed": -1}, "seed"),
    ({"time_limit": 0}, "time_limit"),
    ({"target": "8/8/8/8/8/8/8/8"}, "target_fen"),
    ({"target": "rnbqkbnr/pppppppp/8/8/8/8/PPPPPPPP/RNBQKBNQ"}, "target_fen"),
    ({"demo": "pack", "n_objects": 31}, "n_objects"),
    ({"demo": "conveyor", "n_groups": 0}, "n_sections"),
])
def test_config_errors_name_the_field(kw: dict, field: str) -> None:  # type: ignore[type-arg]
    """Bad settings raise ValueError naming the field."""
    with pytest.raises(ValueError, match=field):
        DemoConfig(**kw)


def test_seed_fans_out_reproducibly() -> None:
    """One seed gives the same scene, noise and solver seeds every time; another seed differs."""
    a, b, c = Seeds.of(3), Seeds.of(3), Seeds.of(4)
    assert a.solver == b.solver and a.solver != c.solver
    assert np.random.default_rng(a.scene).random() == np.random.default_rng(b.scene).random()
    assert np.random.default_rng(a.scene).random() != np.random.default_rng(a.noise).random()
    assert prepare(DemoConfig(seed=3)) == prepare(DemoConfig(seed=3))
    assert prepare(DemoConfig(seed=3)).objects != prepare(DemoConfig(seed=4)).objects


def test_yaw_offsets_of_the_shapes() -> None:
    """A square's far points are its corners (45 degrees off its axes), a cross's its arm tips."""
    assert yaw_offset(PACK_KINDS["red_cube"]) == pytest.approx(math.pi / 4, abs=1e-3)
    assert yaw_offset(PACK_KINDS["yellow_cross"]) % (math.pi / 2) == pytest.approx(0.0, abs=1e-3)
    assert yaw_offset(PACK_KINDS["blue_hexprism"]) == pytest.approx(math.pi / 6, abs=2e-3)
    assert yaw_offset(PACK_KINDS["green_cylinder"]) == 0.0


@pytest.mark.parametrize("yaw", [0.1, 0.6, 1.2, -0.4])
def test_estimate_yaw_of_a_projected_square_top(yaw: float) -> None:
    """The top of a 2.9 cm cube at a known yaw, projected into the overhead camera, gives that yaw back."""
    cam = overhead_camera()
    g = np.linspace(-0.0145, 0.0145, 25)
    x, y = np.meshgrid(g, g)
    c, s = math.cos(yaw), math.sin(yaw)
    pts = np.stack([0.45 + c * x.ravel() - s * y.ravel(), 0.3 + s * x.ravel() + c * y.ravel(),
                    np.full(x.size, 0.029)], axis=1)
    pr = project(pts, cam)
    got = cap_yaw(pr.uv, pr.depth, cam, PACK_KINDS["red_cube"])
    diff = (got - yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4
    assert abs(diff) < math.radians(1.0)


def test_board_differences_name_the_squares() -> None:
    """A missing and a wrong piece are listed by square."""
    diff = board_differences("4k3/8/8/8/8/8/4P3/4K3", "4k3/8/8/8/8/8/4p3/8")
    assert diff == ("e1: want wk, found nothing", "e2: want wp, found bp")
    assert board_differences("4k3/8/8/8/8/8/8/4K3", "4k3/8/8/8/8/8/8/4K3") == ()


def test_slot_differences_count_unpacked_objects() -> None:
    """A wrong class in a compartment and objects left out are both reported; a full packing is clean."""
    spec = prepare(DemoConfig(demo="pack", seed=1, n_objects=6, n_classes=3))
    empty = {s.name: None for s in spec.slots}
    assert len(slot_differences(spec, empty)) == 3
    packed = dict(empty)
    free = list(spec.slots)
    for ob in spec.objects:
        k = next(i for i, s in enumerate(free) if s.type == ob.type)
        packed[free.pop(k).name] = ob.type
    assert slot_differences(spec, packed) == ()
    name = next(n for n, t in packed.items() if t is not None)
    other = next(s.type for s in spec.slots if s.type != packed[name])
    wrong = dict(packed, **{name: other})
    assert any(d.startswith(f"{name}: takes") for d in slot_differences(spec, wrong))


def test_selector_keeps_one_piece_per_free_square() -> None:
    """With surplus pieces, only as many per type as there are free target squares, the nearest first."""
    spec = prepare(DemoConfig(seed=0, target="4k3/8/8/8/8/8/4P3/4K3", scatter_all=True))
    e1 = square_center("e1")
    on_e1 = Piece("wk", (e1[0], e1[1]), e1[2], 0.085, 1.0, (0.0, 0.0))
    near = Piece("wp", (0.5, -0.25), 0.0, 0.045, 1.0, (1.0, 0.0))
    far = Piece("wp", (0.2, 0.6), 0.0, 0.045, 1.0, (2.0, 0.0))
    bk = Piece("bk", (0.5, 0.3), 0.0, 0.085, 1.0, (3.0, 0.0))
    pieces = Pieces((on_e1, near, far, bk))
    select = task_of(spec).selector(pieces, spec.slots)
    assert select is not None
    xy = [p.xy for p in (near, far, bk)]
    assert select(xy, ["wp", "wp", "bk"]) == [0, 2]


def test_frame_world_calls_back_every_k_steps() -> None:
    """The recording world steps exactly as asked and calls back once per K steps across calls."""
    seen: list[int] = []
    with _FrameWorld(10, lambda w: seen.append(w.steps)) as w:
        w.step(25)
        w.step(7)
        assert w.steps == 32
    assert seen == [10, 20, 30]


def test_the_arm_between_the_depth_samples_still_hides_a_spot() -> None:
    """A 14 cm column 2 cm from a spot, which the depth samples of `_hidden` miss: perception reads it as an
    unknown blob that tall, so the spot counts as hidden (the loop looks again) rather than as holding an unknown
    object. A column as tall as an object, or a spot 10 cm away, is not hidden."""
    import pybullet as pb

    from arrange.perception import DetectParams, detect, locate
    from arrange.pipeline import _hidden, arm_hides
    from arrange.sim.camera import render
    from arrange.sim.world import World

    cam = overhead_camera()
    spot = (0.40, 0.20, 0.0)
    above = max(k.height for k in PACK_KINDS.values()) + 0.015  # as a packing run sets it
    a = math.radians(225)
    seen = []
    for half_height in (0.07, 0.015):
        with World() as w:
            floor = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[1.0, 1.0, 0.05], physicsClientId=w.client)
            pb.createMultiBody(0, -1, floor, basePosition=[0.4, 0.0, -0.05], physicsClientId=w.client)
            col = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[0.008, 0.008, half_height],
                                       rgbaColor=(0.9, 0.9, 0.9, 1.0), physicsClientId=w.client)
            pb.createMultiBody(0, -1, col, basePosition=[spot[0] + 0.02 * math.cos(a), spot[1] + 0.02 * math.sin(a),
                                                         half_height], physicsClientId=w.client)
            frame = render(w, cam)
        pieces = locate(detect(frame, DetectParams(classes=tuple(sorted(PACK_KINDS)))), cam)
        assert len(pieces.unknown) == 1 and pieces.unknown[0].height == pytest.approx(2 * half_height, abs=0.003)
        assert not _hidden(frame, spot, above)
        seen.append((arm_hides(frame, pieces, spot, above), arm_hides(frame, pieces, (0.40, 0.30, 0.0), above)))
    assert seen == [(True, False), (False, False)]


def test_a_staging_cell_the_parked_arm_hides_is_left_out_of_the_plans() -> None:
    """Two classes, 6 out of class, seed 2: the tray stands beside the base, where the parked arm's shoulder (seen
    in perspective) hides the corner of the staging cell. A cross moved there once was read 12 mm off, untyped, and
    its pick slipped; now the run leaves the cell out of its plans (a notice says so), and no move ends there.
    The compartments, all in view, stay in. The cross set down in yellow_cross_0 ends propped on a wall, read
    lying; with no free slot for the neighbour in the hand's way it cannot be stood up, so it is picked up as it
    stands and put back, and the tray ends correct by both readings (before: not correct, left lying)."""
    from arrange.execute import ExecuteParams, execute
    from arrange.pipeline import PARK_SETTLE_STEPS, VIEW_RADIUS, _hidden, run_demo
    from arrange.plan import Plan, park_transit
    from arrange.sim.arm import Arm
    from arrange.sim.camera import render
    from arrange.sim.scene import build
    from arrange.sim.world import World

    cfg = DemoConfig(demo="pack", seed=2, n_objects=12, n_classes=2, resort=6)
    spec = prepare(cfg)
    above = max(k.height for k in spec.kinds.values()) + 0.015
    with World() as w:
        build(w, spec)
        arm = Arm(w)
        rest = (spec.start[0], spec.start[1], 0.25)  # as the run parks
        execute(w, arm, Plan((park_transit(PARK_SETTLE_STEPS),), 0.0, rest, rest), ExecuteParams(final_settle_steps=0),
                go_home=False)
        frame = render(w, overhead_camera())
    hidden = [s.name for s in spec.slots if _hidden(frame, s.pos, above, VIEW_RADIUS)]
    assert hidden == ["staging_0"]
    res = run_demo(cfg)
    texts = [n["text"] for n in res.extras["notices"]]
    assert "staging_0 is partly hidden by the parked arm: left out of the plans" in texts
    assert all(m.slot != "staging_0" for m in res.moves)
    assert any("as the yellow_cross the arm set down in yellow_cross_0, it is picked up as it stands and put back"
               in t for t in texts)
    assert res.correct, res.verdict


def test_an_object_in_the_way_goes_far_if_it_can_else_near_and_out_of_the_way_a_staging_cell_last() -> None:
    """A lying object at the origin; compartments at 5, 10 and 20 cm and a staging cell at 6 cm. With the far
    compartment free it is taken (the staging cell never, however near); without it, the nearest compartment
    out of the way, the staging cell only when no compartment is; none when nothing is out of the way."""
    def slot(name: str, x: float, keep_empty: bool = False) -> Slot:
        return Slot(name, "*" if keep_empty else "cube", (x, 0.0, 0.0), (0.04, 0.04), keep_empty=keep_empty)

    slots = [slot("c5", 0.05), slot("c10", 0.10), slot("c20", 0.20), slot("staging_0", 0.06, keep_empty=True)]
    assert slots[2].pos[0] >= CLEAR_DISTANCE > slots[1].pos[0]
    free = sorted((abs(s.pos[0] - 0.02), k) for k, s in enumerate(slots))  # the object in the way stands at 2 cm
    everywhere = lambda k: True  # noqa: E731
    assert clearing_slot(slots, free, (0.0, 0.0), everywhere) == 2
    near = [c for c in free if c[1] != 2]
    assert clearing_slot(slots, near, (0.0, 0.0), everywhere) == 0
    assert clearing_slot(slots, near, (0.0, 0.0), lambda k: k != 0) == 1
    assert clearing_slot(slots, near, (0.0, 0.0), lambda k: k == 3) == 3
    assert clearing_slot(slots, near, (0.0, 0.0), lambda k: False) is None
