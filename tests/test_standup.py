"""Standing up an object lying on its side: reading it from its points, planning the grip and the spot, and (slow)
the arm doing it in the simulator, checked by perception and by ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arrange.perceived import Lying, Piece, Pieces, UnknownObject
from arrange.perception.lying import lying_pose
from arrange.standup import CORRIDOR_HALF, NoRoom, clear_spots, plan_lay_down, plan_stand_up


def _lying_points(base: tuple[float, float], ang: float, length: float, r_base: float, r_top: float) -> np.ndarray:
    """Top-view points of a tapered body lying along `ang` from `base`, heights falling from the foot to the top."""
    rng = np.random.default_rng(1)
    t = rng.uniform(0.0, length, 4000)
    r = r_base + (r_top - r_base) * t / length
    w = rng.uniform(-1.0, 1.0, 4000) * r
    h = r + np.sqrt(np.maximum(r * r - w * w, 0.0))
    u = np.array([math.cos(ang), math.sin(ang)])
    c = np.array([-u[1], u[0]])
    xy = np.asarray(base) + t[:, None] * u + w[:, None] * c
    return np.column_stack([xy, h])


@pytest.mark.parametrize("ang", [0.3, 2.0, -2.6])
def test_a_lying_body_is_read_from_its_foot(ang: float) -> None:
    """The higher end is the foot; the axis points from it along the body; its length as drawn, its width between
    the top's and the foot's."""
    ly = lying_pose(_lying_points((0.4, 0.2), ang, 0.065, 0.0165, 0.009))
    assert ly is not None
    assert math.hypot(ly.base[0] - 0.4, ly.base[1] - 0.2) < 0.004
    assert ly.axis[0] * math.cos(ang) + ly.axis[1] * math.sin(ang) > 0.99
    assert abs(ly.length - 0.065) < 0.004 and 0.018 < ly.width <= 0.033


def test_round_or_tall_blobs_are_not_read_as_lying() -> None:
    """A round footprint (an upright object) or a blob higher than any lying object is no lying reading."""
    rng = np.random.default_rng(2)
    a, r = rng.uniform(0, 2 * math.pi, 3000), 0.015 * np.sqrt(rng.uniform(0, 1, 3000))
    disc = np.column_stack([0.4 + r * np.cos(a), 0.2 + r * np.sin(a), np.full(3000, 0.03)])
    assert lying_pose(disc) is None
    tall = _lying_points((0.4, 0.2), 0.5, 0.065, 0.0165, 0.009)
    tall[:, 2] += 0.03
    assert lying_pose(tall) is None


def _prism_points(ang: float, lying: bool) -> np.ndarray:
    """Top-view points of the packing scene's hexagonal prism (3.2 cm long, 2.8 cm across flats), lying on a
    flat face along `ang` or standing."""
    rng = np.random.default_rng(3)
    r = 0.014 / math.cos(math.pi / 6)
    if lying:
        t = rng.uniform(0.0, 0.032, 3000)
        w = rng.uniform(-r, r, 3000)
        h = np.where(np.abs(w) <= r / 2, 0.028, 0.014 + 0.014 * (r - np.abs(w)) / (r / 2))
        u = np.array([math.cos(ang), math.sin(ang)])
        xy = np.array([0.5, 0.1]) + t[:, None] * u + w[:, None] * np.array([-u[1], u[0]])
        return np.column_stack([xy, h])
    a, rr = rng.uniform(0, 2 * math.pi, 3000), 0.014 * np.sqrt(rng.uniform(0, 1, 3000))
    return np.column_stack([0.5 + rr * np.cos(a), 0.1 + rr * np.sin(a), np.full(3000, 0.032)])


@pytest.mark.parametrize("ang", [0.2, 1.9])
def test_a_lying_prism_as_wide_as_long_is_read_by_its_top_strip(ang: float) -> None:
    """A hexagonal prism on its side is about as wide as long from above; the flat strip along its top gives its
    axis. Standing, its top is a whole hexagon: no lying reading."""
    ly = lying_pose(_prism_points(ang, True))
    assert ly is not None
    assert abs(ly.axis[0] * math.cos(ang) + ly.axis[1] * math.sin(ang)) > 0.99
    assert abs(ly.length - 0.032) < 0.003
    assert lying_pose(_prism_points(ang, False)) is None


@pytest.mark.parametrize("ang", [0.2, 1.9])
def test_a_wall_beside_a_lying_prism_is_not_read_as_part_of_it(ang: float) -> None:
    """A prism lying against the tray's outer wall: the wall's top (1.4 cm) joins its blob as a low strip beyond
    one end; the reading leaves it out, so the grip lands on the body."""
    pts = _prism_points(ang, True)
    rng = np.random.default_rng(4)
    u = np.array([math.cos(ang), math.sin(ang)])
    t = rng.uniform(0.032, 0.041, 600)
    w = rng.uniform(-0.02, 0.02, 600)
    wall = np.array([0.5, 0.1]) + t[:, None] * u + w[:, None] * np.array([-u[1], u[0]])
    ly = lying_pose(np.vstack([pts, np.column_stack([wall, np.full(600, 0.014)])]))
    assert ly is not None
    assert abs(ly.length - 0.032) < 0.004
    mid = ly.point(0.5 * ly.length)
    assert math.hypot(mid[0] - (0.5 + 0.016 * u[0]), mid[1] - (0.1 + 0.016 * u[1])) < 0.003


def _scene():  # type: ignore[no-untyped-def]
    from arrange.pipeline import prepare
    from arrange.runs import DemoConfig

    return prepare(DemoConfig(demo="chess", seed=0, occupancy=True))


def _lying_obj(xy: tuple[float, float], ang: float = 0.0) -> UnknownObject:
    u = (math.cos(ang), math.sin(ang))
    ly = Lying((xy[0] - 0.03 * u[0], xy[1] - 0.03 * u[1]), u, 0.06, 0.03)
    return UnknownObject(xy, 0.0, 0.033, (0.0, 0.0), "unlike every calibrated type", "wb", 0.1, False, ly)


def test_stand_up_plan_grips_across_the_body_and_keeps_the_corridor_clear() -> None:
    """The grip closes across the body, 3.3 cm from the foot; every spot offered keeps objects out of the
    sideways hand's corridor and off the board."""
    spec = _scene()
    obj = _lying_obj((0.45, 0.45), 0.4)
    near = Piece("wp", (0.42, 0.52), 0.0, 0.045, 1.0, (0.0, 0.0))
    st = plan_stand_up(obj, Pieces((near,), (obj,)), spec)
    assert abs(math.cos(st.yaw - 0.4)) < 1e-9 and st.grip_s == pytest.approx(0.033)
    assert {s.side for s in st.spots} == {1, -1}
    for s in st.spots:
        b = math.atan2(s.xy[1], s.xy[0])
        d = np.array([-math.sin(b), math.cos(b)]) * s.side
        rel = np.array(near.xy) - np.array(s.xy)
        assert not (-0.28 < rel @ d < 0.06 and abs(rel @ np.array([d[1], -d[0]])) < CORRIDOR_HALF + 0.02)
        assert not (0.275 - 0.03 < s.xy[0] < 0.675 + 0.03 and abs(s.xy[1]) < 0.2 + 0.03)  # off the board


def test_no_room_to_grip_is_a_typed_refusal() -> None:
    """Another object where a finger comes down, or a tall one under the hand: NoRoom, naming it and giving where
    it stands; a short one under the hand, or one beside the fingers, is no obstacle."""
    spec = _scene()
    obj = _lying_obj((0.45, 0.45), 0.0)  # the grip 3.3 cm from the foot at x 0.42: (0.453, 0.45), across is y
    beside = Piece("wp", (0.453, 0.49), 0.0, 0.045, 1.0, (0.0, 0.0))
    with pytest.raises(NoRoom, match=r"\(0.453, 0.490\) stands in the way of the fingers") as e:
        plan_stand_up(obj, Pieces((beside,), (obj,)), spec)
    assert e.value.blocker == beside.xy  # what the run moves out of the way before it tries again
    tall = Piece("wk", (0.453, 0.54), 0.0, 0.085, 1.0, (0.0, 0.0))
    with pytest.raises(NoRoom, match="in the way of the hand") as e:
        plan_stand_up(obj, Pieces((tall,), (obj,)), spec)
    assert e.value.blocker == tall.xy
    short = Piece("wp", (0.453, 0.54), 0.0, 0.045, 1.0, (0.0, 0.0))
    along = Piece("wk", (0.50, 0.45), 0.0, 0.085, 1.0, (0.0, 0.0))
    plan_stand_up(obj, Pieces((short, along), (obj,)), spec)


def test_a_crowded_table_offers_no_spot() -> None:
    """Objects everywhere on the reach circles: no spot is offered."""
    xs = np.arange(-0.7, 0.71, 0.08)
    objs = np.array([(x, y) for x in xs for y in xs])
    assert clear_spots((0.4, 0.3), objs, np.zeros((0, 4))) == ()


def test_no_spot_has_an_object_under_the_forearm() -> None:
    """The forearm reaches 4 cm above the table 27 cm behind the sideways hand: no spot offered has an object
    there (a rook 28 cm behind a spot near the base was struck)."""
    rook = np.array([(0.319, 0.391)])
    spots = clear_spots((0.043, 0.424), rook, np.zeros((0, 4)))
    assert spots
    for sp in spots:
        b = math.atan2(sp.xy[1], sp.xy[0])
        d = np.array([-math.sin(b), math.cos(b)]) * sp.side
        rel = rook[0] - np.array(sp.xy)
        along, across = float(rel @ d), float(rel @ np.array([d[1], -d[0]]))
        assert not (-0.30 < along < 0.04 and abs(across) < CORRIDOR_HALF + 0.02), (sp, along, across)


def test_a_piece_on_its_head_is_gripped_on_its_stem_to_be_laid_down() -> None:
    """The lay-down of a rook on its head grips 2 cm below its top (under its base, on its stem), may turn the hand
    either way, lets go with the hand's edge above the table; a lying or upright reading is no such move."""
    spec = _scene()
    obj = UnknownObject((0.45, 0.35), 0.0, 0.05, (0.0, 0.0), "a wr standing on its head", "wr", 1.0,
                        upside_down=True)
    st = plan_lay_down(obj, Pieces((), (obj,)), spec)
    assert st.grip == pytest.approx((0.45, 0.35, 0.03)) and st.either_way and st.spots
    assert st.release_z >= 0.036
    with pytest.raises(NoRoom, match="does not look like a piece on its head"):
        plan_lay_down(UnknownObject((0.45, 0.35), 0.0, 0.05, (0.0, 0.0), "?", "wr", 0.5), Pieces(()), spec)
    crowd = tuple(Piece("wq", (0.45 + 0.04 * math.cos(a), 0.35 + 0.04 * math.sin(a)), 0.0, 0.075, 1.0, (0.0, 0.0))
                  for a in np.linspace(0.0, 2 * math.pi, 12, endpoint=False))
    with pytest.raises(NoRoom, match="in the way"):
        plan_lay_down(obj, Pieces(crowd, (obj,)), spec)


def test_the_arm_turns_a_piece_on_its_head_over() -> None:
    """A rook standing on its head: perception marks it, the arm lays it on its side, perception reads it lying,
    the arm stands it up; ground truth finds it on its base and perception types it."""
    from arrange.execute import run_stand_up
    from arrange.perception import DetectParams, detect, locate
    from arrange.scenes.kinds import CHESS_KINDS
    from arrange.scenes.rig import overhead_camera
    from arrange.sim.arm import Arm
    from arrange.sim.bullet import pb
    from arrange.sim.camera import render
    from arrange.sim.scene import body_base_pose, pose_of
    from arrange.sim.world import World

    spec = _scene()
    cam = overhead_camera()
    kind = CHESS_KINDS["wr"]
    with World() as w:
        w.add_table()
        body = w.load_urdf(kind.urdf, (0.45, 0.35, kind.height + 0.0005), pb.getQuaternionFromEuler((math.pi, 0, 0.3)))
        w.step(100)
        arm = Arm(w)

        def look() -> Pieces:
            arm.move_line((0.3, 0.0, 0.3), 0.0)
            w.step(60)
            return locate(detect(render(w, cam), DetectParams(classes=tuple(sorted(CHESS_KINDS)))), cam)

        (obj,) = look().unknown
        assert obj.upside_down
        log = run_stand_up(w, arm, plan_lay_down(obj, Pieces((), (obj,)), spec))
        assert log.outcome == "stood", log.message
        (lying,) = look().unknown
        assert lying.lying is not None
        log = run_stand_up(w, arm, plan_stand_up(lying, Pieces((), (lying,)), spec))
        assert log.outcome == "stood", log.message
        after = look()
        assert [p.type for p in after.pieces] == ["wr"] and not after.unknown
        assert pose_of(*body_base_pose(w, body)).upright


@pytest.mark.slow
@pytest.mark.parametrize("k,ang", [(5, 0.7), (3, 2.0), (20, 1.2)])
def test_the_arm_stands_a_lying_piece_up(k: int, ang: float) -> None:
    """A chess piece tipped over beside the board is read as lying, gripped, set down upright at a clear spot,
    and then read by perception as its own type where ground truth finds it standing."""
    from arrange.execute import ExecuteParams, execute, run_stand_up, run_transit
    from arrange.perception import DetectParams, detect, locate
    from arrange.plan import Plan, park_transit, unpark_transit
    from arrange.scenes.rig import overhead_camera
    from arrange.sim.arm import Arm
    from arrange.sim.bullet import pb
    from arrange.sim.camera import render
    from arrange.sim.scene import body_base_pose, build, pose_of
    from arrange.sim.world import World

    spec = _scene()
    cam = overhead_camera()
    with World() as w:
        built = build(w, spec)
        arm = Arm(w)
        w.step(30)
        body = built.object_ids[k]
        pos, _ = body_base_pose(w, body)
        q = pb.getQuaternionFromAxisAngle((-math.sin(ang), math.cos(ang), 0.0), math.pi / 2)
        pb.resetBasePositionAndOrientation(body, (pos[0], pos[1], 0.03), q, physicsClientId=w.client)
        w.step(240)
        rest = (spec.start[0], spec.start[1], 0.25)
        park = Plan((park_transit(30),), 0.0, rest, rest)
        execute(w, arm, park, ExecuteParams(final_settle_steps=0), go_home=False)

        def look() -> Pieces:
            return locate(detect(render(w, cam), DetectParams(classes=tuple(sorted(spec.kinds)))), cam)

        pieces = look()
        (obj,) = [u for u in pieces.unknown if u.lying is not None]
        st = plan_stand_up(obj, pieces, spec)
        run_transit(w, arm, unpark_transit((st.grip[0], st.grip[1], st.travel_z)))
        log = run_stand_up(w, arm, st)
        assert log.outcome == "stood", log.message
        execute(w, arm, park, ExecuteParams(final_settle_steps=0), go_home=False)
        p, o = body_base_pose(w, body)
        assert pose_of(p, o).upright
        after = look()
        assert not after.unknown
        assert any(pc.type == spec.objects[k].type and math.hypot(pc.xy[0] - p[0], pc.xy[1] - p[1]) < 0.01
                   for pc in after.pieces)
