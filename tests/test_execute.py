"""Plans from tours, and their execution with friction grasps: outcomes, grasp checks, real scene assets."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import replace

import numpy as np
import pybullet as pb
import pytest

from arrange.execute import ExecuteParams, Failure, execute
from arrange.plan import (
    CLEARANCE_CAP,
    HAND_BOTTOM,
    PAD_SPAN,
    PickPlace,
    Plan,
    PlanError,
    PlanParams,
    _merged_bands,
    grasp_height,
    gripper_clearance,
    kind_profile,
    make_plan,
)
from arrange.scenes import SCENES
from arrange.scenes.chess import storage_slots
from arrange.scenes.kinds import CHESS_KINDS, PACK_KINDS
from arrange.scenes.spec import ObjectPose
from arrange.sim.arm import Arm
from arrange.sim.scene import build, object_poses
from arrange.sim.world import World
from arrange.solver.greedy import greedy_tour
from arrange.solver.types import Move

R_MIN = 0.28  # as in benchmarks/pick_place.py: closer to the base the Panda needs contorted postures


def _spec(name: str, seed: int):
    return SCENES[name].sample(np.random.default_rng(seed), SCENES[name].config(r_min=R_MIN))


# --- plans (pure) -----------------------------------------------------------------


def test_plan_takes_pick_from_problem_and_place_from_slots():
    """Pick points are the problem's item positions, place points the slot centres, types match."""
    spec = _spec("chess", 0)
    prob = spec.nominal_problem()
    tour = greedy_tour(prob)
    plan = make_plan(prob, tour, spec)
    assert len(plan) == 32
    for st, mv in zip(plan.steps, tour, strict=True):
        assert st.pick[:2] == prob.items[mv.item].pos[:2] and st.pick[2] == 0.0
        slot = spec.slots[mv.placeholder]
        assert st.place == slot.pos and st.slot == slot.name and st.type == slot.type
        kd = spec.kinds[st.type]
        assert st.grasp_z + HAND_BOTTOM >= kd.height  # the hand clears the top of what it grips
        assert st.grasp_z < kd.height
        assert kd.width < st.release_width <= st.open_width <= 0.08
        assert st.travel_z > max(k.height for k in spec.kinds.values())


def test_plan_rejects_bad_tours():
    """Moving an item twice, filling a placeholder twice, wrong types or indices: PlanError naming it."""
    spec = _spec("pack", 0)
    prob = spec.nominal_problem()
    good = greedy_tour(prob)
    with pytest.raises(PlanError, match="moved twice"):
        make_plan(prob, (good[0], Move(good[0].item, good[1].placeholder)), spec)
    with pytest.raises(PlanError, match="filled twice"):
        make_plan(prob, (good[0], Move(good[1].item, good[0].placeholder)), spec)
    with pytest.raises(PlanError, match="item"):
        make_plan(prob, (Move(99, 0),), spec)
    wrong = next(p for p in range(prob.n_placeholders) if prob.placeholders[p].type != prob.items[0].type)
    with pytest.raises(PlanError, match="type"):
        make_plan(prob, (Move(0, wrong),), spec)
    with pytest.raises(PlanError, match="item_yaw"):
        make_plan(prob, good, spec, item_yaw=[0.0])


def test_grasp_height_keeps_the_hand_above_the_object():
    """Grip heights keep the hand above the object's top; with single_band the pads stay on one band."""
    for kd in [*CHESS_KINDS.values(), *PACK_KINDS.values()]:
        gz = grasp_height(kd, PlanParams())
        assert gz + HAND_BOTTOM >= kd.height + PlanParams().hand_margin - 1e-9 and gz < kd.height
        prm = PlanParams(single_band=True)
        gz = grasp_height(kd, prm)
        assert gz + HAND_BOTTOM >= kd.height + prm.hand_margin - 1e-9 and gz < kd.height
        bands = _merged_bands(kind_profile(kd))
        lo, hi = gz + PAD_SPAN[0], gz + PAD_SPAN[1]
        assert len(bands) == 1 or any(z0 <= lo and hi <= z1 for z0, z1, _ in bands), kd.type
    low = CHESS_KINDS["wk"].__class__(**{**CHESS_KINDS["wk"].__dict__, "grasp_z": 0.02})
    assert grasp_height(low, PlanParams()) == pytest.approx(low.height - HAND_BOTTOM + prm.hand_margin)


def test_profiles_bound_the_objects():
    """Height profiles start at the base, reach the top and their widest band holds the footprint."""
    for kd in [*CHESS_KINDS.values(), *PACK_KINDS.values()]:
        prof = kind_profile(kd)
        assert prof[0][0] == 0.0
        assert max(b[1] for b in prof) == pytest.approx(kd.height, abs=1e-6)
        assert 2 * max(b[2] for b in prof) >= kd.base_width - 1e-9


def test_gripper_clearance_geometry():
    """Nothing near: the cap; an object between the open fingers' path: overlap; the yaw matters."""
    prof = ((0.0, 0.05, 0.015),)
    at = (0.4, 0.0, 0.0)
    assert gripper_clearance(0.0, at, 0.02, 0.05, []) == CLEARANCE_CAP
    beside = [(0.4 + 0.045, 0.0, 0.0, prof)]  # on the closing axis, where a finger goes down
    assert gripper_clearance(0.0, at, 0.02, 0.05, beside) < 0
    assert gripper_clearance(math.pi / 2, at, 0.02, 0.05, beside) > 0.005


def test_plan_turns_fingers_away_from_neighbours():
    """With neighbours on the x axis, the chosen closing direction avoids them."""
    spec = _spec("pack", 1)
    kd = spec.kinds[spec.objects[0].type]
    prob = spec.problem([(0.45, 0.30), (0.45 + 0.05, 0.30), (0.45 - 0.05, 0.30)], [spec.objects[0].type] * 3)
    plan = make_plan(prob, (Move(0, next(p for p, s in enumerate(spec.slots) if s.type == kd.type)),), spec)
    st = plan.steps[0]
    assert abs(math.sin(st.pick_yaw)) > 0.7 or not kd.symmetric


def test_plan_opens_less_wide_between_neighbours_on_every_side():
    """A cube turned 67 degrees amid neighbours at 5 cm on every side (a full tray): both face-square closing directions
    meet a neighbour at the usual opening, so the plan opens narrower (never below the cube plus 3 mm a side),
    and comes closer to clearing them."""
    spec = _spec("pack", 1)
    cube = spec.kinds["red_cube"]
    around = [(0.45 + dx, 0.30 + dy) for dx in (-0.05, 0.0, 0.05) for dy in (-0.05, 0.0, 0.05) if dx or dy]
    free = Counter(s.type for s in spec.slots)
    free["red_cube"] -= 1
    types = [t for t, n in sorted(free.items()) for _ in range(n)][: len(around)]
    prob = spec.problem([(0.45, 0.30), *around[: len(types)]], ["red_cube", *types])
    slot = next(p for p, s in enumerate(spec.slots) if s.type == "red_cube")
    yaws = [1.17] + [0.0] * len(types)
    wide = make_plan(prob, (Move(0, slot),), spec, PlanParams(min_open_margin=PlanParams().open_margin), yaws)
    plan = make_plan(prob, (Move(0, slot),), spec, item_yaw=yaws)
    assert wide.steps[0].pick_clearance < 0
    st = plan.steps[0]
    assert cube.width + 2 * 0.003 - 1e-9 <= st.open_width < wide.steps[0].open_width
    assert st.pick_clearance > wide.steps[0].pick_clearance
    assert st.release_width <= st.open_width


def test_a_narrower_opening_still_passes_over_a_rooks_crown():
    """A rook among pawns 4 cm away on every side, in the fingers' way at the usual opening: the opening may
    shrink, never below the crown the fingertips pass on the way down to its stem (2.9 cm) plus 3 mm a side."""
    spec = _spec("chess", 1)
    around = [(0.45 + 0.04 * math.cos(a), 0.30 + 0.04 * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 8,
                                                                                          endpoint=False)]
    prob = spec.problem([(0.45, 0.30), *around], ["wr"] + ["wp"] * len(around))
    slot = next(p for p, s in enumerate(spec.slots) if s.type == "wr")
    st = make_plan(prob, (Move(0, slot),), spec).steps[0]
    assert st.open_width >= 0.029 + 2 * 0.003 - 1e-9


# --- execution ------------------------------------------------------------------


def _body_pose(world: World, body: int) -> tuple[np.ndarray, float]:
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=world.client)
    z_axis = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
    return np.array(pos), math.acos(max(-1.0, min(1.0, float(z_axis[2]))))


def _primitive(world: World, shape: str, xy: tuple[float, float], size: float, h: float) -> int:
    c = world.client
    if shape == "cylinder":
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=size / 2, height=h, physicsClientId=c)
    else:
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(size / 2, size / 2, h / 2), physicsClientId=c)
    b = pb.createMultiBody(0.04, col, -1, basePosition=(xy[0], xy[1], h / 2), physicsClientId=c)
    pb.changeDynamics(b, -1, lateralFriction=1.2, spinningFriction=0.003, rollingFriction=0.0002, physicsClientId=c)
    world.allow_sleep(b)
    return b


def _step(k: int, pick: tuple[float, float], place: tuple[float, float], size: float, h: float, yaw: float = 0.4):
    gz = max(0.6 * h, h - HAND_BOTTOM + 0.006)
    return PickPlace(k, k, k, "x", 0, (pick[0], pick[1], 0.0), (place[0], place[1], 0.0), gz, size, size + 0.016,
                     size + 0.012, h, yaw, yaw, 0.05, 0.05, travel_z=h + gz + 0.03)


@pytest.mark.parametrize("shape,size,h", [("cylinder", 0.025, 0.03), ("cylinder", 0.03, 0.08), ("box", 0.03, 0.05)])
def test_primitives_picked_and_placed_upright(shape, size, h):
    """Cylinders and boxes of piece size are carried by friction and put down upright within 2 mm."""
    with World() as w:
        w.add_table()
        arm = Arm(w)
        b = _primitive(w, shape, (0.45, 0.3), size, h)
        w.step(20)
        st = _step(0, (0.45, 0.3), (0.5, -0.2), size, h)
        log = execute(w, arm, Plan((st,), st.travel_z, (0.3, 0, 0.25), (0.3, 0, 0.25)))
        (s,) = log.steps
        assert s.outcome == "placed" and s.attempts == 1
        assert s.grip_gap > 0.5 * size and s.carry_gap == pytest.approx(s.grip_gap, abs=0.003)
        assert 0 < s.steps <= log.total_steps and s.sim_seconds == pytest.approx(s.steps * w.config.time_step)
        pos, tilt = _body_pose(w, b)
        assert math.hypot(pos[0] - 0.5, pos[1] + 0.2) < 0.002 and tilt < 0.05
        assert pos[2] == pytest.approx(h / 2, abs=0.002)


def test_missed_grasp_detected_and_retried():
    """Closing on nothing is seen from the finger gap alone: retried up to the bound, reported 'reached'."""
    with World() as w:
        w.add_table()
        arm = Arm(w)
        st = _step(0, (0.45, 0.3), (0.5, -0.2), 0.03, 0.05)
        log = execute(w, arm, Plan((st,), st.travel_z, (0.3, 0, 0.25), (0.3, 0, 0.25)), ExecuteParams(max_attempts=2))
        (s,) = log.steps
        assert s.outcome == "reached" and s.attempts == 2 and s.grip_gap < 0.004
        assert log.counts["reached"] == 1 and not log.all_placed


@pytest.mark.parametrize("pick", [(0.2172, -0.1064), (0.0, 0.235)])
def test_pick_close_to_the_arms_base_is_reached_on_another_elbow_branch(pick: tuple[float, float]):
    """An object 0.24 m from the base (knocked there): the posture above it cannot go straight down, another
    one found from the grip up can; it is picked and placed upright."""
    with World() as w:
        w.add_table()
        arm = Arm(w)
        b = _primitive(w, "cylinder", pick, 0.03, 0.05)
        w.step(20)
        st = _step(0, pick, (0.5, -0.2), 0.03, 0.05, yaw=0.0)
        log = execute(w, arm, Plan((st,), st.travel_z, (0.3, 0, 0.25), (0.3, 0, 0.25)))
        (s,) = log.steps
        assert s.outcome == "placed", s.message
        pos, tilt = _body_pose(w, b)
        assert math.hypot(pos[0] - 0.5, pos[1] + 0.2) < 0.003 and tilt < 0.05


def test_unreachable_pick_is_an_ik_failure():
    """A pick point out of reach gives an 'ik_failure' outcome and the next step still runs."""
    with World() as w:
        w.add_table()
        arm = Arm(w)
        b = _primitive(w, "cylinder", (0.45, 0.3), 0.03, 0.05)
        w.step(20)
        far = _step(0, (1.4, 0.0), (0.5, -0.2), 0.03, 0.05)
        ok = _step(1, (0.45, 0.3), (0.5, -0.2), 0.03, 0.05)
        log = execute(w, arm, Plan((far, ok), ok.travel_z, (0.3, 0, 0.25), (0.3, 0, 0.25)))
        assert [s.outcome for s in log.steps] == ["ik_failure", "placed"]
        pos, _ = _body_pose(w, b)
        assert math.hypot(pos[0] - 0.5, pos[1] + 0.2) < 0.003


def test_object_that_cannot_be_carried_to_its_slot_is_put_back_upright():
    """A slot out of reach: no IK on the carry, the object is set down again where it was picked, upright, and the
    fingers let go of it."""
    with World() as w:
        w.add_table()
        arm = Arm(w)
        b = _primitive(w, "cylinder", (0.45, 0.3), 0.03, 0.05)
        w.step(20)
        st = _step(0, (0.45, 0.3), (1.4, 0.0), 0.03, 0.05)
        log = execute(w, arm, Plan((st,), st.travel_z, (0.3, 0, 0.25), (0.3, 0, 0.25)))
        (s,) = log.steps
        assert (s.outcome, s.failure) == ("ik_failure", Failure.NO_IK_CARRY) and "put back" in s.message
        assert s.carry_gap > 0.5 * 0.03  # it was held when the carry failed
        pos, tilt = _body_pose(w, b)
        assert math.hypot(pos[0] - 0.45, pos[1] - 0.3) < 0.003 and tilt < 0.05
        assert arm.finger_gap() > 0.03 + 0.005


def test_object_that_cannot_be_lowered_onto_its_slot_is_put_back_upright():
    """A slot behind the base, beside the table and 0.9 m below its top: the carry reaches the point above it
    at travel height, the lowering has no IK; the object is carried back and set down upright where it was
    picked, and the fingers let go of it."""
    with World() as w:
        w.add_table()
        arm = Arm(w)
        b = _primitive(w, "cylinder", (0.45, 0.3), 0.03, 0.05)
        w.step(20)
        st = replace(_step(0, (0.45, 0.3), (-0.35, -0.35), 0.03, 0.05), place=(-0.35, -0.35, -0.9))
        log = execute(w, arm, Plan((st,), st.travel_z, (0.3, 0, 0.25), (0.3, 0, 0.25)))
        (s,) = log.steps
        assert (s.outcome, s.failure) == ("ik_failure", Failure.NO_IK_PLACE) and "put back" in s.message
        assert s.carry_gap > 0.5 * 0.03  # held over the slot
        pos, tilt = _body_pose(w, b)
        assert math.hypot(pos[0] - 0.45, pos[1] - 0.3) < 0.003 and tilt < 0.05
        assert arm.finger_gap() > 0.03 + 0.005


@pytest.mark.parametrize("shape,size,h", [("cylinder", 0.03, 0.05), ("cylinder", 0.03, 0.08), ("box", 0.03, 0.05)])
def test_obstructed_slot_is_felt_and_the_object_goes_back_upright(shape, size, h):
    """Something 4 cm tall stands on the slot: the lowering stops at the contact (the tool lags its path), the
    step reports the obstruction and the object goes back to its pick point standing, within 2 cm of it (it
    shifts in the grip at the contact; pressed on further, it tilted and fell over when set down)."""
    with World() as w:
        w.add_table()
        arm = Arm(w)
        b = _primitive(w, shape, (0.45, 0.3), size, h)
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(0.02, 0.02, 0.02), physicsClientId=w.client)
        pb.createMultiBody(0, col, -1, basePosition=(0.5, -0.2, 0.02), physicsClientId=w.client)
        w.step(20)
        st = _step(0, (0.45, 0.3), (0.5, -0.2), size, h)
        log = execute(w, arm, Plan((st,), st.travel_z, (0.3, 0, 0.25), (0.3, 0, 0.25)))
        (s,) = log.steps
        assert (s.outcome, s.failure) == ("reached", Failure.PLACE_OBSTRUCTED), s.message
        pos, tilt = _body_pose(w, b)
        assert math.hypot(pos[0] - 0.45, pos[1] - 0.3) < 0.02 and tilt < 0.05
        assert pos[2] == pytest.approx(h / 2, abs=0.002)


def test_execute_params_validated():
    """Invalid execution tunables are refused naming the field."""
    with pytest.raises(ValueError, match="max_attempts"):
        ExecuteParams(max_attempts=0)
    with pytest.raises(ValueError, match="transit_speed"):
        ExecuteParams(transit_speed=-1.0)
    for lag in (math.nan, 0.0):  # a guard of 0 would stop every lowering at its first step
        with pytest.raises(ValueError, match="place_stop_lag"):
            ExecuteParams(place_stop_lag=lag)


# --- real assets and scenes --------------------------------------------------------


def _upright_in(pose: ObjectPose, place: tuple[float, float, float], tol: float = 0.005) -> bool:
    return pose.upright and math.hypot(pose.pos[0] - place[0], pose.pos[1] - place[1]) <= tol \
        and abs(pose.pos[2] - place[2]) < 0.01


def test_scene_build_and_eight_object_plan():
    """A full chess scene is built and an 8-step plan from the solver's tour is carried out: all placed."""
    spec = _spec("chess", 5)
    with World() as w:
        built = build(w, spec)
        arm = Arm(w)
        w.step(30)
        poses = object_poses(w, built)
        prob = spec.problem([p.pos[:2] for p in poses], [o.type for o in spec.objects])
        plan = make_plan(prob, greedy_tour(prob)[:8], spec)
        log = execute(w, arm, plan)
        final = object_poses(w, built)
        assert log.all_placed, log.counts
        for st in plan.steps:
            assert _upright_in(final[st.item], st.place), (st.type, st.slot, final[st.item])
        moved = {st.item for st in plan.steps}
        for k, (p0, p1) in enumerate(zip(poses, final, strict=True)):  # nothing else was disturbed
            if k not in moved:
                assert math.hypot(p1.pos[0] - p0.pos[0], p1.pos[1] - p0.pos[1]) < 0.003 and p1.upright


@pytest.mark.parametrize("names", [("wb", "yellow_cross"), pytest.param(
    ("wk", "wq", "wr", "wb", "wn", "wp", *PACK_KINDS), marks=pytest.mark.slow)])
def test_every_kind_picked_and_placed_upright(names: tuple[str, ...]):
    """Chess piece kinds and packing classes are picked from the table and placed upright within 5 mm
    (a bishop and a cross by default, every kind in the slow run)."""
    kinds = [CHESS_KINDS[t] if t in CHESS_KINDS else PACK_KINDS[t] for t in names]
    rng = np.random.default_rng(2)
    with World() as w:
        w.add_table()
        arm = Arm(w)
        bodies, steps = [], []
        prm = PlanParams()
        for k, kd in enumerate(kinds):
            pick = (0.33 + 0.08 * (k % 5), 0.30 + 0.08 * (k // 5))
            yaw = float(rng.uniform(-math.pi, math.pi))
            bodies.append(w.load_urdf(kd.urdf, (pick[0], pick[1], 0.0), pb.getQuaternionFromEuler((0, 0, yaw))))
            gz = grasp_height(kd, prm)
            grip_yaw = 0.3 if kd.symmetric else yaw
            place = (0.32 + 0.08 * (k % 5), -0.25 - 0.08 * (k // 5), 0.0)
            steps.append(PickPlace(k, k, k, kd.type, 0, (pick[0], pick[1], 0.0), place, gz, kd.width,
                                   min(0.08, (kd.width if not kd.symmetric else kd.max_width) + 0.016),
                                   kd.width + 0.012, kd.height, grip_yaw, grip_yaw, 0.05, 0.05,
                                   travel_z=0.09 + 0.06 + 0.03))
        w.step(30)
        log = execute(w, arm, Plan(tuple(steps), 0.18, (0.3, 0, 0.25), (0.3, 0, 0.25)))
        for kd, b, st, s in zip(kinds, bodies, steps, log.steps, strict=True):
            pos, tilt = _body_pose(w, b)
            pos_base = pos  # the URDF base frame is the object's base centre up to its centre of mass offset
            assert s.outcome == "placed", (kd.type, s)
            assert math.hypot(pos_base[0] - st.place[0], pos_base[1] - st.place[1]) < 0.005, kd.type
            assert tilt < math.radians(5), kd.type


def test_piece_put_down_at_the_far_storage_corner_stays_upright():
    """A pawn put down on the storage spot farthest from the base stays upright on it while the hand rises out
    (a fast rise there lags the motors and sweeps a finger pad into the pawn)."""
    kd = CHESS_KINDS["bp"]
    far = max(storage_slots(), key=lambda s: math.hypot(s.pos[0], s.pos[1]))
    prm = PlanParams()
    gz = grasp_height(kd, prm)
    open_w = kd.max_width + 2 * prm.open_margin
    for yaw in (0.0, -math.pi / 4):  # the closing direction along, and across, the tool's lag
        with World() as w:
            w.add_table()
            arm = Arm(w)
            pick = (far.pos[0] - 0.03, math.copysign(0.125, far.pos[1]))
            b = w.load_urdf(kd.urdf, (pick[0], pick[1], 0.0))
            w.step(30)
            st = PickPlace(0, 0, 0, kd.type, 0, (*pick, 0.0), far.pos, gz, kd.width, open_w,
                           kd.width + 2 * prm.release_margin, kd.height, yaw, yaw, 0.05, 0.05, far.name,
                           travel_z=0.14)
            log = execute(w, arm, Plan((st,), 0.14, (0.3, 0, 0.25), (0.3, 0, 0.25)))
            pos, tilt = _body_pose(w, b)
            assert log.steps[0].outcome == "placed", yaw
            assert math.hypot(pos[0] - far.pos[0], pos[1] - far.pos[1]) < 0.002 and tilt < math.radians(2), \
                (yaw, pos, math.degrees(tilt))


def test_hand_goes_down_to_a_grasp_without_turning_its_wrist():
    """After a transit that leaves the wrist near its limit the hand goes down to the grasp (and later rises and
    lowers) without turning: asked for the yaw again there, the arm would take the other equivalent and sweep
    the open fingers through a half turn among the neighbours."""
    kd = CHESS_KINDS["bp"]
    prm = PlanParams()
    start, pick, yaw = (0.3698, 0.2653, 0.16), (0.4278, -0.2367), 1.3419  # a transit that ends so (found by search)
    with World() as w:
        w.add_table()
        arm = Arm(w)
        arm.reset(arm.ik(start, 0.4056).q, 0.05)
        b = w.load_urdf(kd.urdf, (pick[0], pick[1], 0.0))
        w.step(30)
        st = PickPlace(0, 0, 0, kd.type, 0, (*pick, 0.0), (pick[0] + 0.06, pick[1], 0.0), grasp_height(kd, prm),
                       kd.width, kd.max_width + 2 * prm.open_margin, kd.width + 2 * prm.release_margin, kd.height,
                       yaw, yaw, 0.05, 0.05, travel_z=start[2])
        low: list[float] = []  # the closing angle whenever the hand is well below travel height

        def watch(world: World) -> bool:
            if arm.tool_pos()[2] < start[2] - 0.03:
                low.append(arm.tool_yaw())
            return True

        w.add_step_hook(watch)
        log = execute(w, arm, Plan((st,), start[2], start, start))
        assert log.steps[0].outcome == "placed"
        turns = [abs((a - yaw + 0.5 * math.pi) % math.pi - 0.5 * math.pi) for a in low]
        assert low and max(turns) < math.radians(5), math.degrees(max(turns))
        _, tilt = _body_pose(w, b)
        assert tilt < math.radians(2)


def test_arm_reaches_every_square_and_compartment():
    """FK-checked IK reaches the grasp pose of every chess square and of every compartment of packing scenes."""
    chess_spec = _spec("chess", 0)
    slots = list(chess_spec.slots)
    squares = [(0.30 + 0.05 * f, -0.175 + 0.05 * r, 0.01) for f in range(8) for r in range(8)]
    for seed in range(3):
        slots += list(_spec("pack", seed).slots)
    prm = PlanParams()
    with World() as w:
        arm = Arm(w)
        tall = CHESS_KINDS["wk"]
        for pos in squares:
            for yaw in (0.0, math.pi / 4, math.pi / 2, -math.pi / 4):
                for z in (grasp_height(tall, prm), 0.2):
                    assert arm.ik((pos[0], pos[1], pos[2] + z), yaw).ok, (pos, yaw, z)
        for sl in slots:
            kd = {**CHESS_KINDS, **PACK_KINDS}[sl.type]
            for yaw in (0.0, math.pi / 2):
                assert arm.ik((sl.pos[0], sl.pos[1], sl.pos[2] + grasp_height(kd, prm)), yaw).ok, sl.name


def test_conveyor_plan_picks_at_belt_height_in_section_order():
    """On the conveyor, items are gripped at the belt's height, their sections in order."""
    from arrange.scenes import kinds as K

    spec = SCENES["conveyor"].sample(np.random.default_rng(0))
    prob = spec.nominal_problem()
    plan = make_plan(prob, greedy_tour(prob), spec)
    assert all(st.pick[2] == pytest.approx(K.BELT_TOP) for st in plan.moves)
    sections = [st.section for st in plan.moves]
    assert sections == sorted(sections) and set(sections) == set(spec.sections)
