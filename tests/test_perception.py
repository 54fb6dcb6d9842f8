"""Perception against ground truth on rendered scenes, final-state reading, unknown/partial objects, pure parts."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import chess
import numpy as np
import pytest

from arrange.perception import DetectParams, PerceptionError, Pieces, detect, load_calibration, locate
from arrange.perception.classify import Calibration, classify
from arrange.perception.locate import Piece, fit_base_circle
from arrange.scenes import SCENES
from arrange.scenes.board import BoardGeometry
from arrange.scenes.chess import board_truth, read_board
from arrange.scenes.packing import read_slots
from arrange.scenes.problems import problem_from_pieces
from arrange.scenes.rig import overhead_camera
from arrange.scenes.spec import SceneObject, SceneSpec
from arrange.sim.camera import CameraNoise, render
from arrange.sim.scene import build, object_poses, slot_contents
from arrange.sim.world import World

CAM = overhead_camera()


def _params(spec: SceneSpec) -> DetectParams:
    return DetectParams(classes=tuple(sorted(spec.kinds)))


@lru_cache(maxsize=8)
def _perceive(scene: str, seed: int, noisy: bool = False):  # type: ignore[no-untyped-def]
    """Sample, build and render one scene; perceive it; return spec, true poses and pieces."""
    sc = SCENES[scene]
    cfg = sc.config(scatter_all=True) if scene == "chess" else sc.config()
    spec = sc.sample(np.random.default_rng(seed), cfg)
    with World() as w:
        built = build(w, spec)
        truth = object_poses(w, built)
        frame = render(w, CAM, CameraNoise.typical() if noisy else None, np.random.default_rng(seed + 100))
    return spec, truth, locate(detect(frame, _params(spec)), CAM)


def _match(pieces: Pieces, truth_xy: np.ndarray) -> tuple[list[int], np.ndarray]:
    """For every true object the index of the nearest perceived piece and the distance."""
    seen = np.array([p.xy for p in pieces.pieces])
    d = np.linalg.norm(truth_xy[:, None, :] - seen[None, :, :], axis=2)
    return list(np.argmin(d, axis=1)), np.min(d, axis=1)


@pytest.mark.parametrize("scene,seed", [("chess", 11), ("pack", 12)])
def test_every_object_found_with_right_class_and_position(scene: str, seed: int) -> None:
    """Every object of a rendered scene is found once, classified right, and located within 1.5 mm."""
    spec, truth, pieces = _perceive(scene, seed)
    assert not pieces.unknown
    assert len(pieces.pieces) == len(spec.objects)
    idx, dist = _match(pieces, np.array([t.pos[:2] for t in truth]))
    assert len(set(idx)) == len(idx)
    assert [pieces.pieces[i].type for i in idx] == [ob.type for ob in spec.objects]
    assert float(np.max(dist)) < 1.5e-3 and float(np.median(dist)) < 0.6e-3


def test_chess_with_camera_noise() -> None:
    """With depth noise, pose error and lighting change the classes stay right and errors stay below 4 mm."""
    spec, truth, pieces = _perceive("chess", 13, noisy=True)
    assert len(pieces.pieces) == 32 and not pieces.unknown
    idx, dist = _match(pieces, np.array([t.pos[:2] for t in truth]))
    assert [pieces.pieces[i].type for i in idx] == [ob.type for ob in spec.objects]
    assert float(np.max(dist)) < 4e-3


def test_conveyor_window_objects_are_found() -> None:
    """On the belt, the objects of the section in the pick window are found with their classes."""
    sc = SCENES["conveyor"]
    spec = sc.sample(np.random.default_rng(3), sc.config())
    with World() as w:
        built = build(w, spec)
        truth = object_poses(w, built)
        frame = render(w, CAM)
    pieces = locate(detect(frame, _params(spec)), CAM)
    x0, x1, y0, y1 = spec.extras["window"]
    inwin = [k for k, t in enumerate(truth) if x0 <= t.pos[0] <= x1 and y0 <= t.pos[1] <= y1]
    assert inwin
    idx, dist = _match(pieces, np.array([truth[k].pos[:2] for k in inwin]))
    assert [pieces.pieces[i].type for i in idx] == [spec.objects[k].type for k in inwin]
    assert float(np.max(dist)) < 1.5e-3
    pp = problem_from_pieces(spec, pieces, region=((x0, x1), (y0, y1)))
    assert len(pp.problem.items) == len(inwin)


def test_packing_with_camera_noise() -> None:
    """With camera noise (including a lighting change) every packing object keeps its colour class."""
    spec, truth, pieces = _perceive("pack", 14, noisy=True)
    assert not pieces.unknown and len(pieces.pieces) == len(spec.objects)
    idx, dist = _match(pieces, np.array([t.pos[:2] for t in truth]))
    assert [pieces.pieces[i].type for i in idx] == [ob.type for ob in spec.objects]
    assert float(np.max(dist)) < 4e-3


def test_arm_is_not_reported_as_an_object() -> None:
    """With the Panda in its home pose in view, its base and links are neither pieces nor unknown objects."""
    from arrange.sim.arm import HOME_Q, Arm

    sc = SCENES["chess"]
    spec = sc.sample(np.random.default_rng(2), sc.config(scatter_all=True))
    with World() as w:
        built = build(w, spec)
        Arm(w).reset(HOME_Q, 0.04)
        truth = object_poses(w, built)
        frame = render(w, CAM)
    pieces = locate(detect(frame, _params(spec)), CAM)
    assert not pieces.unknown and len(pieces.pieces) == 32
    idx, dist = _match(pieces, np.array([t.pos[:2] for t in truth]))
    assert [pieces.pieces[i].type for i in idx] == [ob.type for ob in spec.objects]


def _set_up(spec: SceneSpec) -> SceneSpec:
    """The spec with every object moved into a slot of its type (test set-up, not a demo)."""
    free = {k: s for k, s in enumerate(spec.slots)}
    objs = []
    for ob in spec.objects:
        k = next((k for k, s in free.items() if s.type == ob.type), None)
        if k is None:
            objs.append(ob)
            continue
        s = free.pop(k)
        objs.append(SceneObject(ob.type, (s.pos[0], s.pos[1], s.pos[2]), ob.yaw, ob.section))
    return replace(spec, objects=tuple(objs))


def test_set_up_board_reads_as_its_fen() -> None:
    """A board set up in the start position reads back, by perception, as the start FEN (and as ground truth)."""
    sc = SCENES["chess"]
    spec = _set_up(sc.sample(np.random.default_rng(5), sc.config()))
    with World() as w:
        built = build(w, spec)
        truth_fen = board_truth(spec, object_poses(w, built))
        frame = render(w, CAM)
    pieces = locate(detect(frame, _params(spec)), CAM)
    reading = read_board(pieces)
    assert truth_fen == chess.STARTING_BOARD_FEN
    assert reading.placement == truth_fen
    assert not reading.off_board and not reading.conflicts and not pieces.unknown


def test_packed_tray_reads_as_its_slot_map() -> None:
    """A packed tray reads back, by perception, as the same slot -> class map as the ground truth."""
    sc = SCENES["pack"]
    spec = _set_up(sc.sample(np.random.default_rng(6), sc.config()))
    with World() as w:
        built = build(w, spec)
        truth = {name: (spec.objects[k].type if k is not None else None) for name, k in slot_contents(w, built).items()}
        frame = render(w, CAM)
    reading = read_slots(locate(detect(frame, _params(spec)), CAM), spec.slots)
    assert sum(v is not None for v in truth.values()) == len(spec.objects)
    assert reading.contents == truth
    assert not reading.outside and not reading.conflicts
    with pytest.raises(PerceptionError, match="no object to move"):
        problem_from_pieces(spec, locate(detect(frame, _params(spec)), CAM))


def _custom_world_frame(objects: list[tuple[str, tuple[float, float, float], float]], extra=None):  # type: ignore[no-untyped-def]
    """Render the table with the given (urdf, pos, yaw) objects; `extra(world)` may add more bodies."""
    with World() as w:
        w.add_table()
        for urdf, pos, yaw in objects:
            w.load_urdf(urdf, pos, (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))
        if extra is not None:
            extra(w)
        return render(w, CAM)


def test_touching_objects_are_split() -> None:
    """Two cylinders side by side and a pawn touching a rook are reported as four objects."""
    cyl = "objects/green_cylinder.urdf"
    objs = [(cyl, (0.40, 0.40, 0.0), 0.0), (cyl, (0.40, 0.4305, 0.0), 0.0),
            ("chess/wp.urdf", (0.60, -0.40, 0.0), 0.0), ("chess/br.urdf", (0.60, -0.4305, 0.0), 0.0)]
    pieces = locate(detect(_custom_world_frame(objs)), CAM)
    assert sorted(p.type for p in pieces.pieces) == ["br", "green_cylinder", "green_cylinder", "wp"]
    for _, pos, _ in objs:
        assert min(math.hypot(p.xy[0] - pos[0], p.xy[1] - pos[1]) for p in pieces.pieces) < 3e-3


@pytest.mark.parametrize("t", ["wr", "br", "wp", "bq", "wk"])
def test_a_piece_on_its_head_is_read_as_such(t: str) -> None:
    """A chess piece standing on its head (a rook then looks much like one on its base from above) is an unknown
    object marked upside down with its kind as the best guess; the same piece on its base beside it is typed."""
    import pybullet as pb

    from arrange.scenes.kinds import CHESS_KINDS

    kind = CHESS_KINDS[t]

    def on_head(w: World) -> None:
        w.load_urdf(kind.urdf, (0.55, -0.35, kind.height + 0.0005), pb.getQuaternionFromEuler((math.pi, 0.0, 0.4)))
        w.step(60)

    pieces = locate(detect(_custom_world_frame([(kind.urdf, (0.45, 0.35, 0.0), 0.2)], on_head),
                           DetectParams(classes=tuple(sorted(CHESS_KINDS)))), CAM)
    assert [p.type for p in pieces.pieces] == [t]
    (u,) = pieces.unknown
    assert u.upside_down and u.best_guess == t and u.lying is None
    assert "on its head" in u.reason
    assert math.hypot(u.xy[0] - 0.55, u.xy[1] + 0.35) < 0.005


def test_partly_outside_and_unknown_objects_are_reported() -> None:
    """A piece cut by the image border and an unfamiliar box become UnknownObjects; planning then fails clearly."""
    import pybullet as pb

    def purple_box(w: World) -> None:
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[0.03, 0.01, 0.05], rgbaColor=[0.6, 0.1, 0.8, 1],
                                   physicsClientId=w.client)
        pb.createMultiBody(0, -1, vis, basePosition=[0.55, 0.35, 0.05], physicsClientId=w.client)

    edge_y = CAM.eye[1] + 0.5 * CAM.width / CAM.focal * CAM.eye[2]  # the image's left border on the table
    objs = [("chess/wq.urdf", (0.40, edge_y - 0.005, 0.0), 0.0), ("chess/wk.urdf", (0.40, -0.40, 0.0), 0.0)]
    pieces = locate(detect(_custom_world_frame(objs, purple_box)), CAM)
    assert [p.type for p in pieces.pieces] == ["wk"]
    reasons = sorted(u.reason for u in pieces.unknown)
    assert len(reasons) == 2
    assert any("partly outside" in r for r in reasons) and any("unlike every" in r for r in reasons)
    with pytest.raises(PerceptionError, match="unknown object"):
        pieces.require_known()


def test_fallen_pieces_are_unknown_not_guessed() -> None:
    """Pieces lying on their side are reported as unknown objects, never as some class."""
    import pybullet as pb

    def fallen(w: World) -> None:
        w.load_urdf("chess/wp.urdf", (0.45, 0.35, 0.0145), pb.getQuaternionFromEuler((math.pi / 2, 0.0, 0.3)))
        w.load_urdf("chess/bq.urdf", (0.45, -0.35, 0.0175), pb.getQuaternionFromEuler((math.pi / 2, 0.0, 1.0)))

    pieces = locate(detect(_custom_world_frame([("chess/wk.urdf", (0.40, -0.60, 0.0), 0.0)], fallen)), CAM)
    assert [p.type for p in pieces.pieces] == ["wk"]
    assert len(pieces.unknown) >= 2
    for xy in ((0.45, 0.35), (0.45, -0.35)):
        assert min(math.hypot(u.xy[0] - xy[0], u.xy[1] - xy[1]) for u in pieces.unknown) < 0.05


def test_stored_calibration_matches_a_fresh_one() -> None:
    """A fresh (small) calibration run agrees with the stored file: the assets and detector have not drifted."""
    from arrange.perception.calibrate import CalibrateConfig, collect_samples, scene_kinds

    cal = load_calibration()
    kinds, _ = scene_kinds()
    some = {t: kinds[t] for t in ("wk", "bn", "wp", "red_cube", "yellow_cross")}
    samples = collect_samples(some, CAM, CalibrateConfig(renders_clean=1, renders_noisy=0, seed=99))
    for t in some:
        f = np.array([s.detection.features for s in samples if s.type == t])
        assert len(f) >= 5
        i = cal.types.index(t)
        z = (f.mean(axis=0) - cal.mean[i]) / cal.std[i]
        assert np.all(np.abs(z) < 1.5), (t, z)


def test_calibration_matches_default_camera_and_round_trips() -> None:
    """The stored calibration was made with the default camera, covers every scene type and survives JSON."""
    cal = load_calibration()
    assert cal.camera["width"] == CAM.width and cal.camera["height"] == CAM.height
    assert math.isclose(cal.camera["fov_deg"], CAM.fov_deg, rel_tol=1e-9)
    kinds = set()
    for name in SCENES:
        kinds |= set(SCENES[name].sample(np.random.default_rng(0), SCENES[name].config()).kinds)
    assert kinds <= set(cal.types)
    again = Calibration.from_json(cal.to_json())
    assert again.types == cal.types and np.allclose(again.mean, cal.mean, atol=1e-6)
    assert again.centres == tuple(replace(c, radial=round(c.radial, 7), radius=round(c.radius, 6)) for c in cal.centres)


def test_classify_marks_far_and_ambiguous_features_unknown() -> None:
    """A feature vector between two types or far from all is not guessed into a class."""
    cal = Calibration(types=("a", "b"), features=("x",), mean=np.array([[0.0], [1.0]]), std=np.array([[0.1], [0.1]]))
    assert classify(np.array([0.02]), cal).label == "a"
    mid = classify(np.array([0.5]), cal)
    assert mid.label is None and "ambiguous" in mid.reason
    far = classify(np.array([5.0]), cal)
    assert far.label is None and "unlike" in far.reason and far.best == "b"


def test_fit_base_circle_recovers_centre_from_half_rim() -> None:
    """Points of half a ring (outer radius known) give back the ring's centre to 0.3 mm."""
    rng = np.random.default_rng(1)
    c = np.array([0.4, -0.3])
    ang = rng.uniform(-math.pi / 2, math.pi / 2, 400)
    rad = rng.uniform(0.012, 0.016, 400)
    pts = c + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
    got = fit_base_circle(pts, 0.016, c + [0.003, -0.002])
    assert np.linalg.norm(got - c) < 3e-4  # the outermost point per bin lies slightly inside the rim


def _piece(t: str, xy: tuple[float, float], z: float = 0.01) -> Piece:
    return Piece(t, xy, z, 0.05, 1.0, (0.0, 0.0))


def test_read_board_from_pieces() -> None:
    """Pieces on squares give the FEN placement; pieces beside the board and double squares are reported."""
    g = BoardGeometry()
    ps = Pieces((_piece("wk", (0.50, -0.175)), _piece("bq", (0.45, 0.175)), _piece("wp", (0.30, 0.30), 0.0),
                 _piece("bp", (0.501, -0.176))))
    r = read_board(ps, g)
    b = chess.BaseBoard.empty()
    b.set_piece_at(chess.E1, chess.Piece.from_symbol("K"))
    b.set_piece_at(chess.D8, chess.Piece.from_symbol("q"))
    assert r.placement == b.board_fen()
    assert [p.type for p in r.off_board] == ["wp"] and len(r.conflicts) == 1


def test_problem_from_pieces_errors_name_the_cause() -> None:
    """Too many pieces of a type, or a type the scene lacks, stop planning with a clear message."""
    sc = SCENES["chess"]
    spec = sc.sample(np.random.default_rng(1), sc.config(target_fen="4k3/8/8/8/8/8/8/4K3"))
    ok = problem_from_pieces(spec, Pieces((_piece("wk", (0.3, 0.4), 0.0), _piece("bk", (0.3, -0.4), 0.0))))
    assert len(ok.problem.items) == 2 and len(ok.problem.placeholders) == 2
    with pytest.raises(PerceptionError, match="1 free slot"):
        problem_from_pieces(spec, Pieces((_piece("wk", (0.3, 0.4), 0.0), _piece("wk", (0.3, -0.4), 0.0))))
    with pytest.raises(PerceptionError, match="'red_cube'"):
        problem_from_pieces(spec, Pieces((_piece("red_cube", (0.3, 0.4), 0.0),)))


def test_problem_from_pieces_with_a_selector_for_surplus_pieces() -> None:
    """With the whole set scattered and a two-king target, a selector keeps one piece per target square."""
    from arrange.scenes import task_of

    sc = SCENES["chess"]
    spec = sc.sample(np.random.default_rng(1), sc.config(target_fen="4k3/8/8/8/8/8/8/4K3"))
    many = Pieces((_piece("wk", (0.3, 0.4), 0.0), _piece("bk", (0.3, -0.4), 0.0), _piece("wp", (0.2, 0.5), 0.0)))
    with pytest.raises(PerceptionError, match="wp but 0 free"):
        problem_from_pieces(spec, many)
    pp = problem_from_pieces(spec, many, select=task_of(spec).selector(many, spec.slots))
    assert sorted(p.type for p in pp.items) == ["bk", "wk"]


def _every_slot_filled(demo: str, seed: int, lying: str | None = None):  # type: ignore[no-untyped-def]
    """The demo's scene (as `arrange <demo> --seed N` samples it) with an object of its type standing in every
    slot (the conveyor keeps its first group on the belt); `lying` names a slot that gets its object on its side.
    Returns spec, the filled spec's ground-truth slot map and the perceived pieces."""
    import pybullet as pb

    from arrange.pipeline import prepare
    from arrange.runs import DemoConfig

    spec = prepare(DemoConfig(demo=demo, seed=seed))
    on_belt = tuple(ob for ob in spec.objects if demo == "conveyor" and ob.section == 0)
    yaws = np.linspace(0.0, 2.5, len(spec.slots))
    in_slots = tuple(SceneObject(s.type, s.pos, float(a), 0) for s, a in zip(spec.slots, yaws, strict=True)
                     if s.name != lying)
    filled = replace(spec, objects=in_slots + on_belt)
    with World() as w:
        built = build(w, filled)
        truth = {name: (filled.objects[k].type if k is not None else None)
                 for name, k in slot_contents(w, built).items()}
        if lying is not None:
            s = next(s for s in spec.slots if s.name == lying)
            kind = spec.kinds[s.type]
            w.load_urdf(kind.urdf, (s.pos[0], s.pos[1], s.pos[2] + kind.max_width / 2 + 0.001),
                        pb.getQuaternionFromEuler((math.pi / 2, 0.0, 0.4)))
        frame = render(w, CAM)
    return filled, truth, locate(detect(frame, _params(spec)), CAM)


@pytest.mark.parametrize("demo,seed,where", [
    ("pack", 7, (0.438, -0.076)),  # green cylinder in the end compartment of a one-cell-wide column
    ("pack", 9, (0.564, 0.045)),  # blue hexagonal prism likewise, far from the camera's nadir
    ("conveyor", 2, (0.458, -0.060)),  # the tray row at x = 0.45, beside the 3 cm belt frame
    ("conveyor", 5, (0.450, -0.045)),
])
def test_objects_in_compartments_beside_walls_and_belt_are_classified(demo: str, seed: int,
                                                                       where: tuple[float, float]) -> None:
    """Objects standing in every compartment (lone cells at the tray's edge, the row next to the belt frame)
    are all classified and read in their slots, with the compartment floor (not the table) as support."""
    spec, truth, pieces = _every_slot_filled(demo, seed)
    assert not pieces.unknown, [(u.xy, u.reason) for u in pieces.unknown]
    reading = read_slots(pieces, spec.slots)
    assert all(v is not None for v in truth.values())
    assert reading.contents == truth
    assert not reading.conflicts
    near = [p for p in pieces.pieces if math.hypot(p.xy[0] - where[0], p.xy[1] - where[1]) < 0.015]
    assert len(near) == 1 and abs(near[0].z - spec.slots[0].pos[2]) < 0.002
    on_belt = spec.objects[len(spec.slots):]  # the conveyor's first group, in the pick window
    assert bool(on_belt) == (demo == "conveyor")
    assert sorted(p.type for p in reading.outside) == sorted(ob.type for ob in on_belt)


@pytest.mark.parametrize("seed", [0, 4, 10])
def test_objects_standing_in_compartments_are_located_at_their_centres(seed: int) -> None:
    """Every object standing at a compartment's centre is read there within 2 mm: a cylinder's foot-circle
    fit, which the walls around it can pull aside, falls back to its top cap when it strays."""
    spec, truth, pieces = _every_slot_filled("pack", seed)
    for sl in spec.slots:
        near = min(pieces.pieces, key=lambda q: math.hypot(q.xy[0] - sl.pos[0], q.xy[1] - sl.pos[1]))
        assert near.type == sl.type
        assert math.hypot(near.xy[0] - sl.pos[0], near.xy[1] - sl.pos[1]) < 0.002, (sl.name, near.xy, sl.pos)


def test_object_lying_in_a_lone_compartment_stays_unknown() -> None:
    """An object on its side in a lone edge compartment is an unknown blob there, not a guessed class."""
    spec, truth, pieces = _every_slot_filled("pack", 7, lying="green_cylinder_2")
    slot = next(s for s in spec.slots if s.name == "green_cylinder_2")
    assert truth["green_cylinder_2"] is None
    assert len(pieces.unknown) == 1
    u = pieces.unknown[0]
    assert math.hypot(u.xy[0] - slot.pos[0], u.xy[1] - slot.pos[1]) < 0.03
    assert read_slots(pieces, spec.slots).contents == truth


def test_view_dependent_cap_elongation_alone_does_not_rule_a_type_out() -> None:
    """A far cap elongation (a king's cross seen edge-on) still classifies; a far height does not."""
    cal = Calibration(types=("k", "q"), features=("top", "cap_elong"),
                      mean=np.array([[0.085, 2.1], [0.075, 1.0]]), std=np.array([[0.0012, 0.22], [0.0012, 0.05]]))
    assert classify(np.array([0.085, 3.5]), cal).label == "k"
    tall = classify(np.array([0.095, 2.1]), cal)
    assert tall.label is None and "unlike" in tall.reason


def test_a_leaning_flat_top_reads_its_tilt_and_the_tray_does_not_count_it_placed() -> None:
    """Packing objects rendered in their compartments, some leaning (as on a wall): the plane through each top's
    highest points reads the lean a little low (the band of 3 mm holds the upper part of a leaning top: 11-13
    degrees read 9-11), an upright top under 2 degrees, and the tray's reading names the leans past 7 degrees and
    lists their objects as unsettled (to be picked up and put back) while one of 4 passes."""
    import pybullet as pb

    from arrange.perception import DetectParams, detect, locate
    from arrange.pipeline import prepare
    from arrange.runs import DemoConfig
    from arrange.scenes import task_of
    from arrange.scenes.kinds import PACK_KINDS
    from arrange.scenes.rig import overhead_camera
    from arrange.sim.camera import render
    from arrange.sim.scene import build
    from arrange.sim.world import World

    spec = prepare(DemoConfig(demo="pack", seed=0))
    cam = overhead_camera()
    slot_of_type = {}
    for s in spec.slots:
        slot_of_type.setdefault(s.type, s)
    firsts = {}
    for k, ob in enumerate(spec.objects):
        firsts.setdefault(ob.type, k)
    leans = dict(zip(sorted(firsts), (0.0, 4.0, 11.0, 13.0), strict=True))
    with World() as w:
        built = build(w, spec)
        c = w.client
        for t, k in firsts.items():  # each class's first object into the first compartment of its class
            body, s, a = built.object_ids[k], slot_of_type[t], math.radians(leans[t])
            kind = spec.kinds[t]
            info = pb.getDynamicsInfo(body, -1, physicsClientId=c)
            base = (s.pos[0], s.pos[1], s.pos[2] + 0.5 * kind.width * math.sin(a))
            com, orn = pb.multiplyTransforms(base, pb.getQuaternionFromEuler((0.0, a, 0.0)), info[3], info[4])
            pb.resetBasePositionAndOrientation(body, com, orn, physicsClientId=c)
        frame = render(w, cam)
    pieces = locate(detect(frame, DetectParams(classes=tuple(sorted(PACK_KINDS)))), cam)
    task = task_of(spec)
    for t in firsts:
        s = slot_of_type[t]
        (p,) = [p for p in pieces.pieces if s.covers(p.xy)]
        assert p.type == t and 0.65 * leans[t] - 0.5 <= math.degrees(p.tilt) <= leans[t] + 1.0, (t, p.tilt)
    others = [p for p in pieces.pieces if not any(s.covers(p.xy) for s in slot_of_type.values())]
    assert others and max(math.degrees(p.tilt) for p in others) < 2.0
    leaning = sorted(t for t, a in leans.items() if a > 7.0)
    assert sorted(p.type for p, _ in task.unsettled(pieces)) == leaning
    problems = [q for q in task.read(pieces).problems if " leans " in q]
    assert sorted(q.split()[1] for q in problems) == leaning


@pytest.mark.parametrize("shift", [(0.0, 0.0), (-0.0005, -0.0001), (1.0, 1.0), (-1.0, -1.0)])
def test_the_floor_of_a_full_compartment_is_found_under_its_object(shift: tuple[float, float]) -> None:
    """Every object in a compartment of its class beside full neighbours, centred, a little off or pushed into
    a corner (shift 1 or -1) against two walls: the floor left beside each is a strip of a few pixels, and the
    surface found over each compartment must still be its floor. An area-averaged copy of the height map once
    merged such a strip with the walls' tops: in a run the floor under a cube read 5 mm high and the cube 5 mm
    short, so unknown."""
    import pybullet as pb

    from arrange.camera import project
    from arrange.perception.detect import foreground
    from arrange.pipeline import prepare
    from arrange.runs import DemoConfig
    from arrange.scenes.kinds import PACK_KINDS, TRAY_INNER

    spec = prepare(DemoConfig(demo="pack", seed=10, resort=6))
    free: dict[str, list] = {}
    for s in spec.slots:
        free.setdefault(s.type, []).append(s)
    placed = []
    with World() as w:
        built = build(w, spec)
        for k, ob in enumerate(spec.objects):
            s = free[ob.type].pop(0)
            kind = spec.kinds[ob.type]
            half = kind.max_width / 2 if ob.type == "blue_hexprism" else kind.width / 2  # at yaw 0
            corner = TRAY_INNER / 2 - half - 0.001
            dx, dy = (v * corner if abs(v) == 1.0 else v for v in shift)
            body = built.object_ids[k]
            info = pb.getDynamicsInfo(body, -1, physicsClientId=w.client)
            com, orn = pb.multiplyTransforms((s.pos[0] + dx, s.pos[1] + dy, s.pos[2]), (0.0, 0.0, 0.0, 1.0),
                                             info[3], info[4])
            pb.resetBasePositionAndOrientation(body, com, orn, physicsClientId=w.client)
            placed.append((ob.type, s))
        frame = render(w, CAM)
    params = DetectParams(classes=tuple(sorted(PACK_KINDS)))
    _, support, *_ = foreground(frame, params)
    grid = np.linspace(-0.015, 0.015, 7)
    for t, s in placed:
        ground = np.array([(s.pos[0] + u, s.pos[1] + v, 0.0) for u in grid for v in grid])
        uv = np.round(project(ground, frame.spec).uv).astype(int)
        under = support[uv[:, 1], uv[:, 0]]
        assert np.abs(under - s.pos[2]).max() < 0.0005, (t, s.name, np.round(under * 1000, 1))
    pieces = locate(detect(frame, params), CAM)
    for t, s in placed:
        (p,) = [p for p in pieces.pieces if s.covers(p.xy)]
        assert p.type == t, (t, s.name)
    assert not pieces.unknown
