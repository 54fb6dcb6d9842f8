"""Scenes: deterministic sampling, spacing and reach, FEN targets, problem export, settling, belt."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pybullet as pb
import pytest

from arrange import problem as P
from arrange.perceived import Piece, Pieces
from arrange.scenes import SCENES, chess, conveyor, packing
from arrange.scenes import kinds as K
from arrange.scenes import tray as T
from arrange.scenes.board import BOARD
from arrange.scenes.common import SceneError, placement_errors, scatter
from arrange.scenes.spec import REST_XY, ObjectKind, SceneSpec
from arrange.sim.belt import present
from arrange.sim.scene import body_base_pose, build, max_speed, object_poses, reset_object, slot_contents
from arrange.sim.world import World
from arrange.solver.check import check
from arrange.solver.greedy import greedy_tour

EIGHT = "4k3/p7/8/3qr3/8/8/2PN4/4K2R"  # 8 pieces: bk bp bq br, wp wn wk wr


def _min_pair_distance(xy: list[tuple[float, float]]) -> float:
    return min(math.dist(a, b) for a, b in itertools.combinations(xy, 2))


# --- sampling ------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(SCENES))
def test_sampling_is_deterministic(name):
    """The same seed gives the same spec; another seed gives another one."""
    a = SCENES[name].sample(np.random.default_rng(11))
    b = SCENES[name].sample(np.random.default_rng(11))
    c = SCENES[name].sample(np.random.default_rng(12))
    assert a == b
    assert a.seed == 11
    assert [o.pos for o in a.objects] != [o.pos for o in c.objects]


@pytest.mark.parametrize("seed", range(6))
def test_chess_scatter_spacing_and_reach(seed):
    """Pieces keep min_dist apart, lie 0.25-0.75 m from the base beside the board, white and black on both sides."""
    cfg = chess.Config()
    spec = chess.sample(np.random.default_rng(seed), cfg)
    assert len(spec.objects) == 32 and len(spec.slots) == 32
    xy = [o.pos[:2] for o in spec.objects]
    assert _min_pair_distance(xy) >= cfg.min_dist
    for o in spec.objects:
        x, y = o.pos[:2]
        r_foot = spec.kinds[o.type].base_width / 2
        assert 0.25 <= math.hypot(x, y) <= 0.75 and x >= 0.15 and abs(y) >= 0.22
        assert abs(y) - r_foot >= 0.2  # the foot is off the board
        assert o.pos[2] == 0.0
    for side in (1, -1):
        colours = {o.type[0] for o in spec.objects if o.pos[1] * side > 0}
        assert colours == {"w", "b"}


@pytest.mark.parametrize("seed", range(6))
def test_packing_spacing_tray_and_classes(seed):
    """Objects are spaced, in reach, off the tray; each class has more compartments than objects."""
    cfg = packing.Config(n_objects=14, n_classes=4)
    spec = packing.sample(np.random.default_rng(seed), cfg)
    xy = [o.pos[:2] for o in spec.objects]
    assert len(xy) == 14 and _min_pair_distance(xy) >= cfg.min_dist
    rect = spec.extras["tray_outline"]
    for o in spec.objects:
        x, y = o.pos[:2]
        assert 0.25 <= math.hypot(x, y) <= 0.75 and x >= 0.0
        assert T.rect_distance(x, y, rect) >= 0.03 + spec.kinds[o.type].base_width / 2
    for s in spec.slots:
        assert 0.30 <= math.hypot(*s.pos[:2]) <= 0.60
        assert s.pos[2] == pytest.approx(K.TRAY_FLOOR_THICKNESS) and s.size == (K.TRAY_INNER, K.TRAY_INNER)
    assert T.rect_distance(*REST_XY, rect) >= cfg.rest_clearance
    counts = {t: sum(o.type == t for o in spec.objects) for t in spec.kinds}
    comps = {t: sum(s.type == t for s in spec.slots) for t in spec.kinds}
    assert len(counts) == 4
    for t in counts:
        assert counts[t] >= 2 and cfg.spares[0] <= comps[t] - counts[t] <= cfg.spares[1]
    centres = [s.pos[:2] for s in spec.slots]
    assert _min_pair_distance(centres) == pytest.approx(K.SQUARE)  # one grid, no two compartments on one spot


@pytest.mark.parametrize("seed", range(6))
def test_conveyor_sections_window_and_tray(seed):
    """Each section has >= 2 objects spaced in the pick window on the belt; the tray's 4 rows lie before it."""
    cfg = conveyor.Config(n_objects=15, n_sections=4)
    spec = conveyor.sample(np.random.default_rng(seed), cfg)
    assert spec.sections == (0, 1, 2, 3)
    for s in spec.sections:
        idx = conveyor.section_objects(spec, s)
        assert len(idx) >= 2
        xy = [spec.objects[k].pos[:2] for k in idx]
        assert _min_pair_distance(xy) >= cfg.min_dist
        for k in idx:
            o = spec.objects[k]
            assert conveyor.in_window(*o.pos[:2]) and o.pos[2] == K.BELT_TOP
            r = spec.kinds[o.type].base_width / 2
            assert o.pos[0] - r >= K.BELT_X - K.BELT_WIDTH / 2 and o.pos[0] + r <= K.BELT_X + K.BELT_WIDTH / 2
    assert {round(s.pos[0], 6) for s in spec.slots} <= {0.30, 0.35, 0.40, 0.45}
    assert all(0.30 <= math.hypot(*s.pos[:2]) <= 0.60 for s in spec.slots)
    assert max(s.pos[0] for s in spec.slots) + K.SQUARE / 2 < K.BELT_X - K.BELT_WIDTH / 2
    for t in spec.kinds:
        assert sum(s.type == t for s in spec.slots) > sum(o.type == t for o in spec.objects) >= 2


def test_config_range_checks_name_the_field():
    """Bad settings raise ValueError naming the field and the value."""
    with pytest.raises(ValueError, match=r"chess.Config.min_dist.*0.01"):
        chess.Config(min_dist=0.01)
    with pytest.raises(ValueError, match=r"packing.Config.n_objects"):
        packing.Config(n_objects=3, n_classes=2)
    with pytest.raises(ValueError, match=r"packing.Config.classes"):
        packing.Config(classes=("purple_sphere",), n_classes=1)
    with pytest.raises(ValueError, match=r"conveyor.Config.belt_pitch"):
        conveyor.Config(n_sections=6, belt_pitch=0.9)
    with pytest.raises(ValueError, match=r"conveyor.Config.n_sections"):
        conveyor.Config(n_sections=0)


def test_overcrowded_scatter_is_reported():
    """Asking for more objects than fit raises SceneError naming the config."""
    with pytest.raises(SceneError, match="too|could not place"):
        scatter(np.random.default_rng(0), [0.01] * 50, (0, 0.2, 0, 0.2), lambda x, y, r: True, 0.06, "test.Config",
                tries_per_object=200)


# --- chess targets -----------------------------------------------------------------


def test_standard_start_slots():
    """The default target is the standard start: 32 squares a1..h8 typed by their piece."""
    spec = chess.sample(np.random.default_rng(0))
    names = {s.name: s.type for s in spec.slots}
    assert spec.target == chess.START_FEN
    assert names["e1"] == "wk" and names["d8"] == "bq" and names["a2"] == "wp" and names["g8"] == "bn"
    assert len([n for n in names if n[1] in "1278"]) == 32
    a1 = spec.slots[spec.slot_index("a1")]
    h8 = spec.slots[spec.slot_index("h8")]
    assert a1.pos == pytest.approx((0.30, -0.175, 0.01)) and h8.pos == pytest.approx((0.65, 0.175, 0.01))


def test_small_fen_scatters_only_needed_pieces():
    """An 8-piece FEN gives 8 slots and 8 pieces of the matching types; scatter_all gives all 32."""
    spec = chess.sample(np.random.default_rng(1), chess.Config(target_fen=EIGHT))
    assert len(spec.slots) == 8 and len(spec.objects) == 8
    assert sorted(o.type for o in spec.objects) == sorted(s.type for s in spec.slots)
    assert spec.target == EIGHT
    full = chess.sample(np.random.default_rng(1), chess.Config(target_fen=EIGHT, scatter_all=True))
    assert len(full.objects) == 32 and len(full.slots) == 8


def test_scatter_all_selects_the_needed_pieces():
    """With all 32 scattered, the chess task's selector keeps one piece per target square and the problem
    validates."""
    spec = chess.sample(np.random.default_rng(2), chess.Config(target_fen=EIGHT, scatter_all=True))
    xy = [o.pos[:2] for o in spec.objects]
    types = [o.type for o in spec.objects]
    with pytest.raises(P.ProblemError, match="placeholders"):
        spec.problem(xy, types)
    pieces = Pieces(tuple(Piece(t, (float(x), float(y)), 0.0, 0.05, 1.0, (0.0, 0.0)) for (x, y), t in zip(xy, types,
                                                                                                       strict=True)))
    select = chess.ChessTask(spec).selector(pieces, spec.slots)
    assert select is not None
    keep = select(list(xy), types)
    assert sorted(types[k] for k in keep) == sorted(s.type for s in spec.slots)
    prob = spec.problem([xy[k] for k in keep], [types[k] for k in keep])
    assert check(prob, greedy_tour(prob)).feasible


def test_full_fen_is_accepted():
    """A full FEN (with side to move, castling, clocks) is accepted and reduced to its placement."""
    fen = "rnbqkbnr/pppp1ppp/8/4p3/4P3/8/PPPP1PPP/RNBQKBNR w KQkq e6 0 2"
    assert chess.sample(np.random.default_rng(0), chess.Config(target_fen=fen)).target == fen.split()[0]


@pytest.mark.parametrize(
    ("fen", "why"),
    [
        ("8/8/8/8/8/8/8/8", "empty|king is missing"),
        ("4k3/8/8/8/8/8/8/8", "king is missing"),
        ("4k3/8/8/8/8/8/8/3QK2Q", "2 queens"),
        ("4k3/8/8/8/8/8/8/NNN1K3", "3 knights"),
        ("P3k3/8/8/8/8/8/8/4K3", "pawns on the first or last rank"),
        ("not a fen", "not a FEN"),
        ("4k3/8/8/8/8/8/8/4K3/8", "not a FEN"),
    ],
)
def test_bad_fen_raises_value_error_naming_it(fen, why):
    """Illegal placements and more pieces of a kind than the set has raise ValueError naming the FEN."""
    with pytest.raises(ValueError, match=why) as e:
        chess.Config(target_fen=fen)
    assert "target_fen" in str(e.value) and fen in str(e.value)


def test_square_names_round_trip():
    """Every square centre maps back to its own name; off-board points to None."""
    for f, r in itertools.product("abcdefgh", "12345678"):
        x, y, _ = chess.square_center(f + r)
        assert BOARD.square_of((x, y)) == f + r
    assert BOARD.square_of((0.25, 0.0)) is None and BOARD.square_of((0.5, 0.21)) is None


# --- problem export -------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(SCENES))
def test_problem_export_validates_and_round_trips(name, tmp_path):
    """The nominal problem validates, survives save/load unchanged, and a greedy tour checks feasible."""
    spec = SCENES[name].sample(np.random.default_rng(5))
    prob = spec.nominal_problem()
    assert prob.n_items == len(spec.objects) and prob.n_placeholders == len(spec.slots)
    assert prob.start == REST_XY and prob.end == REST_XY
    assert [p.type for p in prob.placeholders] == [s.type for s in spec.slots]
    path = tmp_path / f"{name}.json"
    P.save(prob, path)
    back = P.load(path)
    assert back.items == prob.items and back.placeholders == prob.placeholders and back.start == prob.start
    verdict = check(back, greedy_tour(back))
    assert verdict.feasible, verdict.errors
    if name == "conveyor":
        assert back.sections == spec.sections


def test_problem_rejects_bad_items():
    """`spec.problem` names the bad argument: unknown type, length mismatch, bad slot index."""
    spec = packing.sample(np.random.default_rng(2))
    xy = [o.pos[:2] for o in spec.objects]
    types = [o.type for o in spec.objects]
    with pytest.raises(ValueError, match="item_types"):
        spec.problem(xy, types[:-1])
    with pytest.raises(ValueError, match=r"item_types\[0\]"):
        spec.problem(xy, ["nothing"] + types[1:])
    with pytest.raises(ValueError, match="slot_indices"):
        spec.problem(xy, types, slot_indices=[999])
    with pytest.raises(P.ProblemError, match="placeholders"):
        spec.problem(xy, types, slot_indices=[0])


def test_conveyor_section_problem_leaves_out_filled_slots():
    """A section's problem has only that section's items and only the free compartments."""
    spec = conveyor.sample(np.random.default_rng(4))
    idx = conveyor.section_objects(spec, 1)
    filled = [spec.slots[0].name, spec.slots[1].name]
    prob, slot_idx = conveyor.section_problem(
        spec, 1, [spec.objects[k].pos[:2] for k in idx], [spec.objects[k].type for k in idx], filled
    )
    assert prob.n_items == len(idx) and set(prob.sections) == {1}
    assert 0 not in slot_idx and 1 not in slot_idx and len(slot_idx) == len(spec.slots) - 2
    assert all(prob.placeholders[k].pos == spec.slots[s].pos[:2] for k, s in enumerate(slot_idx))
    with pytest.raises(ValueError, match="filled"):
        conveyor.free_slots(spec, ["no_such_slot"])


def test_spec_rejects_unknown_types():
    """A spec whose objects use a kind it does not list is refused, naming the object."""
    spec = packing.sample(np.random.default_rng(0))
    kinds = {k: v for k, v in spec.kinds.items() if k != spec.objects[0].type}
    with pytest.raises(ValueError, match=r"objects\[0\].type"):
        SceneSpec(spec.name, spec.objects, (), kinds, 0)


# --- built scenes ---------------------------------------------------------------------


def _settled(world: World, built, spec: SceneSpec, steps: int = 240) -> None:
    world.step(steps)
    poses = object_poses(world, built)
    for k, (o, p) in enumerate(zip(spec.objects, poses, strict=True)):
        start = (o.pos[0], o.pos[1] + float(spec.extras.get("belt_pitch", 0.0)) * o.section)
        assert p.upright, f"object {k} ({o.type}) tipped: tilt {p.tilt:.3f} rad"
        assert math.dist(p.pos[:2], start) < 1e-3, f"object {k} ({o.type}) slid"
        assert p.pos[2] == pytest.approx(o.pos[2], abs=5e-4)
    assert max_speed(world, built) < 5e-3


@pytest.mark.parametrize("name", sorted(SCENES))
def test_built_scene_settles(name):
    """After 1 s of simulation every object stands upright where the spec put it, and still."""
    spec = SCENES[name].sample(np.random.default_rng(8))
    with World() as w:
        built = build(w, spec)
        assert len(built.object_ids) == len(spec.objects)
        assert len(built.fixture_ids) == len(spec.fixtures)
        _settled(w, built, spec)


def test_twin_worlds_agree():
    """Two worlds built from the same seed end in the same state (poses to 1e-9)."""
    out = []
    for _ in range(2):
        spec = packing.sample(np.random.default_rng(21))
        with World() as w:
            built = build(w, spec)
            pb.resetBaseVelocity(built.object_ids[0], (0.3, 0.0, 0.0), physicsClientId=w.client)  # a little drama
            w.step(240)
            out.append(np.array([p.pos + p.orn for p in object_poses(w, built)]))
    assert np.max(np.abs(out[0] - out[1])) <= 1e-9


def test_twin_conveyors_agree_after_the_belt_moves():
    """Two conveyor worlds from one seed agree (to 1e-9) after the belt brought section 1."""
    cfg = conveyor.Config(n_objects=6, n_sections=2, n_classes=2, belt_speed=0.5, belt_accel=1.0)
    out = []
    for _ in range(2):
        spec = conveyor.sample(np.random.default_rng(9), cfg)
        with World() as w:
            built = build(w, spec)
            move = present(w, built, 1)
            out.append((move.steps, np.array([p.pos + p.orn for p in object_poses(w, built)])))
    assert out[0][0] == out[1][0]
    assert np.max(np.abs(out[0][1] - out[1][1])) <= 1e-9


@pytest.mark.parametrize("name", sorted(SCENES))
def test_spec_pickles(name):
    """A spec survives pickling (for worker processes) and stays read-only."""
    import pickle

    spec = SCENES[name].sample(np.random.default_rng(3))
    back = pickle.loads(pickle.dumps(spec))
    assert back == spec
    with pytest.raises(TypeError):
        back.kinds["x"] = back.kinds[spec.objects[0].type]  # type: ignore[index]


def test_spec_to_dict_is_json():
    """`to_dict` gives JSON-ready data listing every placeholder with name, type, position and size."""
    import json

    spec = chess.sample(np.random.default_rng(0))
    doc = json.loads(json.dumps(spec.to_dict()))
    assert doc["target"] == chess.START_FEN and len(doc["placeholders"]) == 32
    assert doc["placeholders"][0] == {"name": "a1", "pos": [0.3, -0.175, 0.01], "type": "wr", "size": [0.05, 0.05]}


def test_slot_contents_and_board_fen():
    """Pieces stood on their target squares are found there; the board FEN equals the target."""
    spec = chess.sample(np.random.default_rng(3), chess.Config(target_fen=EIGHT))
    with World() as w:
        built = build(w, spec)
        assert all(v is None for v in slot_contents(w, built).values())
        free = {s.name: s for s in spec.slots}
        for k, o in enumerate(spec.objects):  # test set-up only: put each piece on a square of its type
            name = next(n for n, s in free.items() if s.type == o.type)
            s = free.pop(name)
            pos = (s.pos[0] + 0.001, s.pos[1] - 0.001, s.pos[2])
            reset_object(w, built.object_ids[k], pos, 0.3)
            assert math.dist(body_base_pose(w, built.object_ids[k])[0], pos) < 1e-6
        w.step(120)
        contents = slot_contents(w, built)
        assert all(v is not None for v in contents.values())
        assert [spec.objects[k].type for k in contents.values()] == [s.type for s in spec.slots]
        assert chess.board_truth(spec, object_poses(w, built)) == EIGHT
        assert {n: spec.objects[k].type for n, k in contents.items() if k is not None} == {
            s.name: s.type for s in spec.slots}
        errs = placement_errors(object_poses(w, built), spec.slots)
        assert max(errs.values()) == pytest.approx(math.sqrt(2) * 0.001, abs=3e-4)


def _rest_on(w: World, body: int, kind: ObjectKind, centre: tuple[float, float, float],
             euler: tuple[float, float, float]) -> None:
    """Test set-up: put a body at rest turned by `euler`, its bounding centre at `centre`."""
    orn = pb.getQuaternionFromEuler(euler)
    m = pb.getMatrixFromQuaternion(orn)
    base = [centre[r] - 0.5 * kind.height * m[3 * r + 2] for r in range(3)]
    info = pb.getDynamicsInfo(body, -1, physicsClientId=w.client)
    com, com_orn = pb.multiplyTransforms(base, orn, info[3], info[4])
    pb.resetBasePositionAndOrientation(body, com, com_orn, physicsClientId=w.client)


def test_a_face_alike_to_the_base_counts_as_standing():
    """Ground truth: a cube on a side face and a cylinder or prism on its top face stand in their compartment
    (nothing tells them from standing on their base); a cube tilted on a wall and a chess piece on its head do
    not."""
    spec = packing.sample(np.random.default_rng(2), packing.Config(n_objects=8, n_classes=4))
    turns = {"red_cube": (math.pi / 2, 0.0, 0.4), "green_cylinder": (math.pi, 0.0, 0.0),
             "blue_hexprism": (0.0, math.pi, 0.2), "yellow_cross": (math.pi, 0.0, 0.0)}
    with World() as w:
        built = build(w, spec)
        free = list(spec.slots)
        placed = {}
        for k, o in enumerate(spec.objects):
            if o.type in turns and o.type not in placed.values():
                s = next(s for s in free if s.type == o.type)
                free.remove(s)
                kind = spec.kinds[o.type]
                _rest_on(w, built.object_ids[k], kind, (s.pos[0], s.pos[1], s.pos[2] + 0.5 * kind.height + 1e-4),
                         turns[o.type])
                placed[s.name] = o.type
        w.step(120)
        contents = slot_contents(w, built)
        assert {n: spec.objects[k].type for n, k in contents.items() if k is not None} == placed
        poses = object_poses(w, built)
        assert all(p.upright for k, p in enumerate(poses) if spec.objects[k].type in placed.values())
        cube = next(k for k, o in enumerate(spec.objects) if o.type == "red_cube")
        kind = spec.kinds["red_cube"]
        s = next(s for s in spec.slots if contents[s.name] == cube)
        _rest_on(w, built.object_ids[cube], kind, (s.pos[0], s.pos[1], s.pos[2] + 0.5 * kind.height), (0.0, 0.5, 0.0))
        assert not object_poses(w, built)[cube].upright and slot_contents(w, built)[s.name] is None
    spec = chess.sample(np.random.default_rng(3), chess.Config(target_fen=EIGHT))
    with World() as w:
        built = build(w, spec)
        rook = next(k for k, o in enumerate(spec.objects) if o.type == "wr")
        sq = next(s for s in spec.slots if s.type == "wr")
        kind = spec.kinds["wr"]
        _rest_on(w, built.object_ids[rook], kind, (sq.pos[0], sq.pos[1], sq.pos[2] + 0.5 * kind.height + 1e-4),
                 (math.pi, 0.0, 0.0))
        w.step(120)
        assert not object_poses(w, built)[rook].upright and slot_contents(w, built)[sq.name] is None


def test_conveyor_present_moves_next_section_into_window():
    """Running the belt brings section 1 into the window (within 1 mm, upright) in bounded steps."""
    cfg = conveyor.Config(n_objects=8, n_sections=2, n_classes=2)
    spec = conveyor.sample(np.random.default_rng(6), cfg)
    with World() as w:
        built = build(w, spec)
        w.step(1200)  # 5 s at rest: resting bodies may have gone to sleep; the belt must still carry them
        t0 = w.steps
        move = present(w, built, 1)
        assert move.reached and move.error < 1e-3 and move.steps == w.steps - t0
        limit = (cfg.belt_pitch / cfg.belt_speed + cfg.belt_speed / cfg.belt_accel) / w.config.time_step
        assert move.steps <= limit + 60
        w.step(30)
        poses = object_poses(w, built)
        for k in conveyor.section_objects(spec, 1):
            assert math.dist(poses[k].pos[:2], spec.objects[k].pos[:2]) < 1e-3 and poses[k].upright
        for k in conveyor.section_objects(spec, 0):  # section 0 moved on downstream by one pitch
            o = spec.objects[k]
            assert poses[k].pos[1] == pytest.approx(o.pos[1] - cfg.belt_pitch, abs=1e-3)
        assert max_speed(w, built) < 5e-3
        again = present(w, built, 1)
        assert again.steps <= 1
        with pytest.raises(ValueError, match="section"):
            present(w, built, 2)


# --- keeping the fingers off the belt ------------------------------------------


def test_conveyor_keep_out_box_holds_the_belt_surface():
    """The conveyor's keep-out box contains the belt surface's collision box at the build and after the belt moved."""
    spec = conveyor.sample(np.random.default_rng(3))
    (box,) = spec.extras["keep_out"]
    with World() as w:
        built = build(w, spec)
        for section in (0, spec.extras["n_sections"] - 1):
            present(w, built, section)
            lo, hi = pb.getAABB(built.fixture_ids["belt"], built.joints["belt"], physicsClientId=w.client)
            assert box[0] <= lo[0] + 1e-3 and hi[0] - 1e-3 <= box[1]
            assert box[2] <= lo[1] + 1e-3 and hi[1] - 1e-3 <= box[3]
            assert box[4] <= lo[2] + 1e-3 and abs(hi[2] - box[5]) <= 2e-3


@pytest.mark.parametrize("seed", range(4))
def test_conveyor_plan_keeps_fingers_off_the_belt(seed):
    """Placing into the tray row beside the belt, the fingers close along the row, clear of the belt surface."""
    from arrange.plan import fixture_clearance, keep_out_boxes, make_plan

    spec = conveyor.sample(np.random.default_rng(seed))
    boxes = keep_out_boxes(spec)
    prob = spec.problem([o.pos[:2] for o in spec.objects], [o.type for o in spec.objects],
                        [o.section for o in spec.objects])
    plan = make_plan(prob, greedy_tour(prob), spec, item_yaw=[o.yaw for o in spec.objects])
    near_belt = [st for st in plan.steps if st.place[0] > 0.44]
    for st in plan.steps:
        assert fixture_clearance(st.place_yaw, st.place, st.grasp_z, st.release_width, boxes) >= 0.004, st.slot
    # the check can fail: closing across the row (along x) there puts a finger on the belt
    for st in near_belt:
        assert fixture_clearance(0.0, st.place, st.grasp_z, st.release_width, boxes) < 0.0
    assert near_belt


def test_fixture_clearance_measures_the_finger_gap_and_bad_boxes_name_the_field():
    """Closing along y beside the belt the finger's side is 1.95 cm from it; a malformed keep-out box is refused."""
    from arrange.plan import FINGER_BOXES, PlanError, fixture_clearance, keep_out_boxes

    box = conveyor.belt_keep_out()
    gap = fixture_clearance(0.5 * math.pi, (0.45, 0.0, K.TRAY_FLOOR_THICKNESS), 0.02, 0.05, (box,))
    assert gap == pytest.approx(box[0] - 0.45 - FINGER_BOXES[0][1], abs=1e-9)
    # high above the belt top nothing counts
    assert fixture_clearance(0.0, (0.45, 0.0, 0.2), 0.02, 0.05, (box,)) == pytest.approx(0.05)
    spec = conveyor.sample(np.random.default_rng(0))
    for bad in ((0.5, 0.4, 0.0, 1.0, 0.0, 0.03), (0.5, 0.6, 0.0, 1.0, 0.0)):
        broken = SceneSpec(spec.name, spec.objects, spec.slots, spec.kinds, spec.seed, spec.fixtures,
                           extras={**spec.extras, "keep_out": (bad,)})
        with pytest.raises(PlanError, match=r"extras\.keep_out\[0\]"):
            keep_out_boxes(broken)
