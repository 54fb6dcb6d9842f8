"""The one orchestrator of a demo run: perceive -> problem -> solve -> plan -> execute -> perceive -> verify.

`run_demo(config) -> DemoResult`. Perception gives the items (never the simulator's ground truth), the
scene's task gives the slots, the stages and the reading of a state, the solver the tour, the executor
carries out the plan; then the scene is rendered again, read by perception and by ground truth, and compared
with the target. If the reading shows objects that are not where the target wants them, the last frame's
pieces become a repair problem (a bounded number of rounds). A scene that presents its objects in stages
(the conveyor's belt stops) runs this per stage.

One seed decides everything (`arrange.runs.Seeds`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from arrange import verify
from arrange.camera import CameraSpec, Frame, project
from arrange.execute import ExecuteParams, StepLog, execute, run_stand_up, run_transit
from arrange.faults import Fault, parse_faults, plan_faults
from arrange.perceived import NothingToMove, PerceptionError, Piece, Pieces, UnknownObject, UnknownObjects
from arrange.perception import DetectParams, detect, estimate_yaw, locate
from arrange.perception.sanity import frame_fault
from arrange.plan import PickPlace, Plan, PlanError, make_plan, park_transit, unpark_transit
from arrange.problem import ANY_TYPE, Item, Placeholder, Problem
from arrange.recall import Seen, as_seen, recall, remember, set_down, set_down_where
from arrange.runs import (
    LAID_DOWN,
    STOOD_UP,
    DemoConfig,
    DemoResult,
    FaultReport,
    MoveRecord,
    Notice,
    RoundRecord,
    Seeds,
)
from arrange.scenes import SCENES, task_of
from arrange.scenes.problems import PerceivedProblem
from arrange.scenes.rig import overhead_camera
from arrange.scenes.spec import SceneSpec, Slot
from arrange.scenes.task import Region, Stage, Task
from arrange.sim import belt
from arrange.sim.arm import Arm
from arrange.sim.camera import CameraNoise, render
from arrange.sim.faults import Injector
from arrange.sim.scene import BuiltScene, build
from arrange.sim.world import World
from arrange.solver import Move, SolveControl, SolveParams, solve
from arrange.solver.params import DEMO_METHODS
from arrange.solver.rearrange import REARRANGEMENT_METHODS
from arrange.standup import NoRoom, StandUp, plan_lay_down, plan_stand_up

PARK_SETTLE_STEPS = 30
SCENE_SETTLE_STEPS = 30
MAX_STAND_UPS = 4  # lying objects stood up per repair round at most
MAX_RESEATS = 4  # objects picked up and put back in their own compartments per repair round at most
MAX_CLEARS = 4  # objects moved out of the way of gripping a lying one, per repair round at most (the hand spans four
# squares along a rank beside a piece lying there)
CLEAR_DISTANCE = 0.16  # m from the lying object: where an object moved out of the way goes at least
FRAME_RETRIES = 3  # a frame that fails its sanity check is taken again this many times at most

Callback = Callable[..., None]
StopAsked = Callable[[], str]  # "" to go on, else why to stop (e.g. "SIGINT")


class Interrupted(Exception):
    """A stop was asked (a signal): the run ends after the current move, with verify and report as usual."""


class _Clock:
    """Wall time per stage (render, perceive, solve, execute, ...), summed over the run."""

    def __init__(self) -> None:
        self.t: dict[str, float] = {}

    def add(self, stage: str, seconds: float) -> None:
        self.t[stage] = self.t.get(stage, 0.0) + seconds

    def run(self, stage: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.add(stage, time.perf_counter() - t0)


class _Run:
    """The state of one run: world, arm, camera, task, clocks and the callbacks."""

    def __init__(self, cfg: DemoConfig, spec: SceneSpec, world: World, built: BuiltScene, arm: Arm,
                 seeds: Seeds, on_move: Callback | None, clock: _Clock, stop: StopAsked | None = None) -> None:
        self.cfg, self.spec, self.world, self.built, self.arm = cfg, spec, world, built, arm
        self.task: Task = task_of(spec)
        self.cam: CameraSpec = overhead_camera()
        self.noise = CameraNoise.typical() if cfg.noise else None
        self.noise_rng = np.random.default_rng(seeds.noise)
        self.solver_seed = seeds.solver
        self.on_move = on_move
        self.stop_asked: StopAsked = stop or (lambda: "")
        self.clock = clock
        self.detect_params = DetectParams(classes=tuple(sorted(spec.kinds)))
        self.rounds: list[RoundRecord] = []
        self.moves: list[MoveRecord] = []
        self.last: Pieces | None = None  # the latest reading, while nothing has moved since
        self.parked = False
        self.bad_slots: set[str] = set()
        self.view_checked = False  # whether the slots the parked arm hides were looked for
        self.filled: set[str] = set()  # slots where a move of this run ended "placed"
        self.warnings: list[str] = []  # what the run went on despite (unknown blobs left on the belt)
        self.yaws: dict[tuple[float, float], float] = {}  # pixel of a detection -> its yaw (non-round kinds)
        self.injector: Injector | None = None  # the run's faults (ground truth; the loop never asks it)
        self.notices: list[Notice] = []  # what the loop noticed on its own
        self.replan = False  # a move went wrong: end the round, read the scene afresh, plan again
        self.moves_this_round = 0
        self.last_frame: Frame | None = None
        self.round_moves: tuple[PickPlace, ...] = ()  # the pick-and-place steps of the round being executed
        self.travel_z = 0.0  # and its travel height
        self.hidden_above = max(k.height for k in spec.kinds.values()) + HIDDEN_ABOVE
        self.memory: tuple[Seen, ...] = ()  # every typed object where it was last read (plans of strict runs)
        self.recalled: set[tuple[float, float]] = set()  # blobs planned from memory (each noticed once)
        self.found = 0  # pieces the stages' first readings found to work on (kept when a stage raises)

    def later(self, st: PickPlace) -> tuple[PickPlace, ...]:
        """The round's moves after `st`."""
        k = next((i for i, m in enumerate(self.round_moves) if m is st), len(self.round_moves))
        return self.round_moves[k + 1:]

    def notice(self, kind: str, text: str) -> None:
        self.notices.append(Notice(len(self.moves), self.world.sim_time, kind, text))

    @property
    def strict(self) -> bool:
        """Plan from where everything stands and read the scene again after any surprise (runs with faults,
        scenes that start from a position)."""
        return bool(self.spec.extras.get("occupancy"))

    def still_as_planned(self, st: PickPlace, later: Sequence[PickPlace] = ()) -> str:
        """A fresh look before a move (the arm above the previous slot): is the object to pick still where it was
        seen, and are the slots of this move and of the round's later moves still free? When the arm hides this
        move's pick point or slot, it steps out of the view for a second look. "" when so, else what changed."""
        pieces = self.perceive()
        frame = self.last_frame
        assert frame is not None
        slot = self.slot_named(st.slot)
        if self.hides(frame, pieces, st.pick) or self.hides(frame, pieces, slot.pos):
            self.step_aside(st, slot)
            pieces = self.perceive()
            frame = self.last_frame
            assert frame is not None
            if self.hides(frame, pieces, st.pick) or self.hides(frame, pieces, slot.pos):
                self.notice("look", "the arm still hid them: it looked again from the park pose")
                run_transit(self.world, self.arm, park_transit(PARK_SETTLE_STEPS))
                pieces = self.perceive()
                frame = self.last_frame
                assert frame is not None
                travel = st.travel_z if st.travel_z > 0 else self.travel_z
                run_transit(self.world, self.arm, unpark_transit((st.pick[0], st.pick[1], travel)))
        pieces = self.for_plan(pieces)
        there = any(math.hypot(p.xy[0] - st.pick[0], p.xy[1] - st.pick[1]) < PICK_MOVED
                    and (p.type == st.type or p.occluded) for p in pieces.pieces)
        if not there and not self.hides(frame, pieces, st.pick):
            return f"the {st.type} to pick is no longer at ({st.pick[0]:.3f}, {st.pick[1]:.3f})"
        seen = _seen(pieces)
        picks: list[tuple[float, float, float]] = []
        for k, step in enumerate((st, *later)):
            picks.append(step.pick)  # what the moves up to this one take away leaves its spot free
            slot = self.slot_named(step.slot)
            if k and self.hides(frame, pieces, slot.pos):
                continue  # a later look sees it
            inside = [xy for xy in seen if slot.covers(xy)
                      and all(math.hypot(xy[0] - q[0], xy[1] - q[1]) >= PICK_MOVED for q in picks)]
            if inside:
                leaving = [q for q in picks if slot.covers(q[:2])]
                if leaving:  # the object a move takes away from here stands off the point it is to be picked at
                    moved = min(math.dist(xy, q[:2]) for xy in inside for q in leaving)
                    return (f"slot {slot.name} is no longer free as planned: the object to be taken from it "
                            f"stands {100 * moved:.1f} cm off where it was read")
                return f"slot {slot.name} is no longer free"
        return ""

    def hides(self, frame: Frame, pieces: Pieces, xyz: tuple[float, float, float]) -> bool:
        return arm_hides(frame, pieces, xyz, self.hidden_above)

    def slot_named(self, name: str) -> Slot:
        return next(s for s in self.spec.slots if s.name == name)

    def remember_set_down(self, pc: Piece, st: PickPlace) -> None:
        """Remember `pc` where the step `st` set it down (its wrist turned it from the yaw it was read at)."""
        yaw = self.yaws.get(pc.pixel)
        self.memory = set_down(self.memory, pc, self.slot_named(st.slot),
                               None if yaw is None else yaw + st.place_yaw - st.pick_yaw)

    def stand_up(self, pieces: Pieces, rnd: int, section: int,
                 recalled_too: Sequence[tuple[float, float]] = ()) -> Pieces:
        """Stand up the objects perception sees lying on their side (one at a time, each planned from a fresh
        reading; a piece seen on its head is laid on its side first), so that they can be typed and planned;
        returns the reading after the last. A neighbour standing
        where the hand must go is moved aside first (`clear_way`); one that still cannot be stood up is tried
        again in the next round, when the others have moved. A blob that memory types is taken to lean where it
        stood, not to lie, unless it stands at one of `recalled_too` (picked up upright, it stayed as it was)."""
        failed: list[tuple[float, float]] = []
        cleared = 0
        for _ in range(2 * MAX_STAND_UPS + MAX_CLEARS):
            untyped = self.for_plan(pieces).unknown  # a blob memory types leans where it stood: it is not lying
            lying = [u for u in pieces.unknown if (u.lying is not None or u.upside_down)
                     and (u in untyped or any(math.dist(u.xy, r) <= PICK_MOVED for r in recalled_too))
                     and all(math.hypot(u.xy[0] - f[0], u.xy[1] - f[1]) > PICK_MOVED for f in failed)]
            if not lying:
                break
            u = lying[0]
            try:
                # a piece on its head is laid on its side first; the next reading sees it lying
                st = self.grip_plan(u, pieces)
            except NoRoom as e:
                if e.blocker is not None and cleared < MAX_CLEARS:
                    cleared += 1
                    moved = self.clear_way(pieces, u, e.blocker, rnd, section)
                    if moved is not None:
                        pieces = moved
                        continue
                self.notice("move", f"cannot stand up the object lying at ({u.xy[0]:.3f}, {u.xy[1]:.3f}): {e}")
                failed.append(u.xy)
                pieces = self.put_back_as_it_stands(u, pieces, rnd, section) or pieces
                continue
            self.check_stop()
            t0 = time.perf_counter()
            if self.parked:
                run_transit(self.world, self.arm, unpark_transit((st.grip[0], st.grip[1], st.travel_z)))
                self.parked = False
            log = run_stand_up(self.world, self.arm, st)
            self.clock.add("execute", time.perf_counter() - t0)
            what = "standing up the object lying" if u.lying is not None else "laying down the piece on its head"
            if log.outcome != "stood":
                self.notice("move", f"{what} at ({u.xy[0]:.3f}, {u.xy[1]:.3f}): {log.message}")
                failed.append(u.xy)
            done = STOOD_UP if u.lying is not None else LAID_DOWN
            pieces = self.extra_move_done(MoveRecord(
                len(self.moves), rnd, section, -1, -1, "", "(lying)" if u.lying is not None else "(on its head)",
                (float(u.xy[0]), float(u.xy[1])), done if log.outcome == "stood" else log.outcome, 1, log.message,
                log.sim_seconds))
        return pieces

    def put_back_as_it_stands(self, u: UnknownObject, pieces: Pieces, rnd: int, section: int) -> Pieces | None:
        """A blob read lying that cannot be stood up, in the compartment the arm set an object of its guess down in
        (propped on a wall there rather than lying flat): picked up as it stands and put back as that object; the
        reading after it, or None when memory has no such object."""
        s = set_down_where(self.memory, u)
        if s is None or s.slot is None or s.slot.name in self.bad_slots:
            return None
        if s.yaw is not None:
            self.yaws[u.pixel] = s.yaw
        _, after = self.move_one(as_seen(s, u), pieces, self.spec.slots.index(s.slot), rnd, section, (
            f"the object lying at ({u.xy[0]:.3f}, {u.xy[1]:.3f}) cannot be stood up; as the {s.type} the arm set down "
            f"in {s.slot.name}, it is picked up as it stands and put back"))
        return after

    def extra_move_done(self, mr: MoveRecord) -> Pieces:
        """Record a move outside the round's plan (a stand-up, a neighbour moved aside), park and read again."""
        self.moves.append(mr)
        if self.on_move is not None:
            self.on_move(len(self.moves), len(self.moves), mr)
        self.last = None
        self.park()
        pieces = self.perceive()
        self.last = pieces
        return pieces

    def clear_way(self, pieces: Pieces, lying: UnknownObject, blocker: tuple[float, float], rnd: int,
                  section: int) -> Pieces | None:
        """Move the object standing in the way of gripping a lying one to a free slot of its class
        (`clearing_slot`); the reading after it, or None when the blocker is no typed object, no such slot is
        free or the move failed (the lying object is then left for a later round)."""
        lying_xy = lying.xy
        pc = min(pieces.pieces, key=lambda p: math.hypot(p.xy[0] - blocker[0], p.xy[1] - blocker[1]), default=None)
        if pc is None or math.hypot(pc.xy[0] - blocker[0], pc.xy[1] - blocker[1]) > 0.005:
            return None
        seen = _seen(pieces)
        free = sorted((math.hypot(s.pos[0] - pc.xy[0], s.pos[1] - pc.xy[1]), k) for k, s in enumerate(self.spec.slots)
                      if not (s.fill or s.type not in (ANY_TYPE, pc.type) or s.name in self.bad_slots
                              or any(s.covers(xy, 0.005) for xy in seen)))
        best = clearing_slot(self.spec.slots, free, lying_xy, lambda k: self._out_of_the_way(pieces, lying, pc, k))
        if best is None:
            return None
        slot = self.spec.slots[best]
        outcome, after = self.move_one(pc, pieces, best, rnd, section, (
            f"the {pc.type} at ({pc.xy[0]:.3f}, {pc.xy[1]:.3f}) stands in the way of gripping the object lying at "
            f"({lying_xy[0]:.3f}, {lying_xy[1]:.3f}): moved to {slot.name}"))
        return after if outcome == "placed" else None

    def grip_plan(self, u: UnknownObject, pieces: Pieces) -> StandUp:
        """The stand-up of a lying object, or the lay-down of a piece on its head, around `pieces` (NoRoom)."""
        return plan_stand_up(u, pieces, self.spec) if u.lying is not None else plan_lay_down(u, pieces, self.spec)

    def _out_of_the_way(self, pieces: Pieces, lying: UnknownObject, pc: Piece, k: int) -> bool:
        """Whether, with `pc` standing in slot k instead, nothing it does blocks the grip on the lying object."""
        at = self.spec.slots[k].pos
        moved = replace(pc, xy=(float(at[0]), float(at[1])))
        after = Pieces(tuple(moved if p is pc else p for p in pieces.pieces), pieces.unknown)
        try:
            self.grip_plan(lying, after)
        except NoRoom as e:
            return e.blocker is None or math.dist(e.blocker, moved.xy) > 0.005
        return True

    def reseat(self, pieces: Pieces, rnd: int, section: int) -> Pieces:
        """Pick up and put back each object in a compartment of its own class that the camera does not read as
        placed: its flat top leans (on a wall, on a neighbour's edge), or only memory types it (left leaning by a
        neighbour's pick). A plan leaves such an object where it is; the grasp stands it up, and one it leaves
        as it was and that perception reads lying is stood up (`stand_up`). Each spot is tried once a round;
        returns the reading after the last."""
        tried: list[tuple[float, float]] = []
        index = {s.name: k for k, s in enumerate(self.spec.slots)}
        for _ in range(MAX_RESEATS):
            seen = {p.pixel for p in pieces.pieces}
            planned = self.for_plan(pieces)
            recalled = [(p, s.name) for p in planned.pieces if p.pixel not in seen
                        for s in self.spec.slots if s.type == p.type and s.covers(p.xy)]
            todo = [(p, name, why) for p, name, why in
                    [(p, n, "leans in") for p, n in self.task.unsettled(planned)]
                    + [(p, n, "is no longer typed in") for p, n in recalled]
                    if name not in self.bad_slots and all(math.dist(p.xy, t) > PICK_MOVED for t in tried)]
            if not todo:
                break
            p, name, why = todo[0]
            tried.append(p.xy)
            _, pieces = self.move_one(p, pieces, index[name], rnd, section, (
                f"the {p.type} at ({p.xy[0]:.3f}, {p.xy[1]:.3f}) {why} its compartment {name}: picked up and "
                f"put back"))
            # still untyped there, or in the compartment, and read as lying (pushed far over, propped on a wall):
            # stand it up instead
            still = [u.xy for u in pieces.unknown if u.lying is not None
                     and (math.dist(u.xy, p.xy) <= PICK_MOVED or self.spec.slots[index[name]].covers(u.xy))]
            if still:
                pieces = self.stand_up(pieces, rnd, section, recalled_too=still)
        return pieces

    def move_one(self, pc: Piece, pieces: Pieces, k: int, rnd: int, section: int, why: str) -> tuple[str, Pieces]:
        """Carry the object `pc` of the reading `pieces` into slot k, outside the round's plan (noticed as `why`);
        the move's outcome and the reading after it."""
        slot = self.spec.slots[k]
        # every other object seen is an item too (each on a placeholder of its own where it stands), so that the
        # grasp keeps clear of the neighbours at the pick and at the place
        rest = [p for p in pieces.pieces if p.pixel != pc.pixel]
        items = tuple(Item((p.xy[0], p.xy[1]), p.type) for p in (pc, *rest))
        places = (Placeholder((slot.pos[0], slot.pos[1]), pc.type),
                  *(Placeholder((p.xy[0], p.xy[1]), p.type) for p in rest))
        prob = Problem(items, places, tuple(self.spec.start[:2]), tuple(self.spec.start[:2]))
        try:
            plan = make_plan(prob, (Move(0, 0),), self.spec, placeholder_slots=(k,) * len(places),
                             pick_z=[p.z for p in (pc, *rest)],
                             item_yaw=[self.yaws.get(p.pixel, 0.0) for p in (pc, *rest)])
        except PlanError:
            return "no plan", pieces
        self.check_stop()
        self.notice("move", why)
        if self.parked:
            plan = plan.after(unpark_transit(plan.start))
            self.parked = False
        t0 = time.perf_counter()
        log = execute(self.world, self.arm, plan, ExecuteParams(final_settle_steps=0), go_home=False)
        self.clock.add("execute", time.perf_counter() - t0)
        step = log.steps[0] if log.steps else None
        outcome = step.outcome if step is not None else "stopped"
        if outcome == "placed" and self.strict:
            self.remember_set_down(pc, plan.moves[0])
        after = self.extra_move_done(MoveRecord(
            len(self.moves), rnd, section, -1, -1, slot.name, pc.type, (float(pc.xy[0]), float(pc.xy[1])), outcome,
            step.attempts if step is not None else 0, step.message if step is not None else "",
            step.sim_seconds if step is not None else 0.0))
        return outcome, after

    def step_aside(self, st: PickPlace, slot: Slot) -> None:
        """Swing the arm about its base, at travel height, to the side farther from the next move's spots (the
        arm over a neighbouring spot hides them from the camera)."""
        self.notice("look", "the arm hid the next move's spots: it stepped aside for a second look")
        x, y, z = (float(v) for v in self.arm.tool_pos())
        r, b = math.hypot(x, y), math.atan2(y, x)
        spots = (st.pick, slot.pos)
        cands = [(r * math.cos(b + d), r * math.sin(b + d)) for d in (ASIDE_TURN, -ASIDE_TURN)]
        ax, ay = max(cands, key=lambda c: min(math.hypot(c[0] - q[0], c[1] - q[1]) for q in spots))
        self.arm.move_line((ax, ay, z), speed=ExecuteParams().transit_speed, settle=False, arc=True)

    def check_stop(self) -> None:
        """Raise `Interrupted` when a stop was asked (checked between moves and between rounds)."""
        why = self.stop_asked()
        if why:
            raise Interrupted(why)

    # --- stages --------------------------------------------------------------
    def perceive(self) -> Pieces:
        """Render the overhead camera (again, when a frame fails its sanity check) and find the typed objects;
        remember each object's yaw estimate."""
        for attempt in range(FRAME_RETRIES + 1):
            frame = self.clock.run("render", render, self.world, self.cam, self.noise,
                                   self.noise_rng if self.noise else None)
            if self.injector is not None:
                frame = self.injector.frame(frame, len(self.moves))
            why = frame_fault(frame)
            if not why:
                self.last_frame = frame
                break
            self.notice("frame", f"{why}; taken again" if attempt < FRAME_RETRIES else why)
        else:
            raise PerceptionError(f"the camera gave no usable frame in {FRAME_RETRIES + 1} tries ({why})")
        t0 = time.perf_counter()
        if self.strict and self.parked and not self.view_checked:
            self.leave_out_of_view(frame)
        dets = detect(frame, self.detect_params)
        pieces = locate(dets, self.cam)
        self.yaws = {}
        for det in dets.items:
            kind = self.spec.kinds.get(det.classification.label or "")
            if kind is not None and kind.yaw_period > 0:
                self.yaws[det.pixel] = estimate_yaw(det, self.cam, kind)
        if self.strict:
            self.memory = remember(self.memory, pieces, self.yaws,
                                   lambda s: _hidden(frame, (*s.xy, s.piece.z), self.hidden_above))
        self.clock.add("perceive", time.perf_counter() - t0)
        return pieces

    def leave_out_of_view(self, frame: Frame) -> None:
        """Leave out of every plan the slots that must end empty (a staging cell, a buffer square) and that the
        parked arm partly hides from the camera (its shoulder, seen in perspective, near the base): an object
        put there could not be read, nor picked from where it was seen."""
        self.view_checked = True
        for s in self.spec.slots:
            if s.keep_empty and not s.fill and _hidden(frame, s.pos, self.hidden_above, VIEW_RADIUS):
                self.bad_slots.add(s.name)
                self.notice("reading", f"{s.name} is partly hidden by the parked arm: left out of the plans")

    def for_plan(self, pieces: Pieces) -> Pieces:
        """The reading a strict run plans from: an untyped blob where an object of its nearest type was read
        before (left leaning by a neighbour's pick) is that object, with its remembered height and yaw."""
        if not self.strict:
            return pieces
        out, found = recall(self.memory, pieces)
        for u, s in found:
            if s.yaw is not None:
                self.yaws[u.pixel] = s.yaw
            key = (round(u.xy[0], 2), round(u.xy[1], 2))
            if key not in self.recalled:
                self.recalled.add(key)
                before = "read there before" if s.slot is None else f"the arm set down in {s.slot.name}"
                self.notice("reading", f"the object at ({u.xy[0]:.3f}, {u.xy[1]:.3f}) is no longer typed ({u.reason}):"
                                       f" planned as the {s.type} {before}")
        return out

    def park(self) -> None:
        """Move the arm behind its base (out of the overhead camera's view) and let things settle."""
        t0 = time.perf_counter()
        if self.parked:
            self.world.step(PARK_SETTLE_STEPS)
        else:
            rest = (self.spec.start[0], self.spec.start[1], 0.25)
            execute(self.world, self.arm, Plan((park_transit(PARK_SETTLE_STEPS),), 0.0, rest, rest),
                    ExecuteParams(final_settle_steps=0), go_home=False)
            self.parked = True
        self.clock.add("execute", time.perf_counter() - t0)

    def usable_spec(self, without_filled: bool = False) -> SceneSpec:
        """The scene without the slots where placing failed for want of a path (they stay free, unused),
        and with `without_filled` also without the slots this run has filled (a later stage's objects go into
        the compartments left)."""
        skip = self.bad_slots | (self.filled if without_filled else set())
        if not skip:
            return self.spec
        return replace(self.spec, slots=tuple(s for s in self.spec.slots if s.name not in skip))

    def full_slot_indices(self, plan_spec: SceneSpec, idx: tuple[int, ...]) -> tuple[int, ...]:
        names = {s.name: k for k, s in enumerate(self.spec.slots)}
        return tuple(names[plan_spec.slots[k].name] for k in idx)

    def solve_round(self, rnd: int, section: int, pp: PerceivedProblem, n_pieces: int,
                    plan_spec: SceneSpec) -> RoundRecord:
        prob = pp.problem
        params = self.cfg.solve_params(self.solver_seed)
        control = SolveControl(stop_when=lambda: bool(self.stop_asked()))  # a signal stops a long solve too
        sol = self.clock.run("solve", solve, prob, params, control)
        if not sol.tour or sol.status not in ("optimal", "feasible"):
            raise RuntimeError(f"the solver found no tour ({sol.status}: {sol.message})")
        greedy = solve(prob, SolveParams(method="greedy"))
        rec = RoundRecord(rnd, section, prob, self.full_slot_indices(plan_spec, pp.slot_indices), sol, greedy.cost,
                          n_pieces, greedy.tour)
        self.rounds.append(rec)
        return rec

    def execute_round(self, rec: RoundRecord, pp: PerceivedProblem, total_hint: int, plan_spec: SceneSpec) -> None:
        """Plan the round's tour (from the park pose, if parked) and run it, reporting every move."""
        plan = make_plan(rec.problem, rec.solution.tour, plan_spec, placeholder_slots=pp.slot_indices,
                         pick_z=[p.z for p in pp.items], item_yaw=[self.yaws.get(p.pixel, 0.0) for p in pp.items])
        if self.parked:
            plan = plan.after(unpark_transit(plan.start))
            self.parked = False
        self.round_moves, self.travel_z = plan.moves, plan.travel_z
        t0 = time.perf_counter()
        frames0 = self.clock.t.get("frames", 0.0)
        self.last = None

        def on_step(st: PickPlace, log: StepLog) -> None:
            self.moves_this_round += 1
            if log.outcome == "placed":
                self.filled.add(st.slot)
                if self.strict:
                    self.remember_set_down(pp.items[st.item], st)
            elif self.strict:
                what = log.message or log.outcome
                self.notice("move", f"move {len(self.moves) + 1} ({st.type} to {st.slot}): {what}")
                self.replan = True
            if log.failure.slot_unusable:
                self.bad_slots.add(st.slot)  # no way into (or out of) this slot: later rounds use another one
            it = rec.problem.items[st.item]
            mr = MoveRecord(len(self.moves), rec.round, rec.section, st.item, st.placeholder, st.slot, it.type,
                            (float(it.pos[0]), float(it.pos[1])), log.outcome, log.attempts, log.message,
                            log.sim_seconds)
            self.moves.append(mr)
            if self.on_move is not None:
                self.on_move(len(self.moves), max(total_hint, len(self.moves)), mr)

        def stop() -> str:
            return self.stop_asked() or ("replan" if self.replan else "")

        self.replan = False
        self.moves_this_round = 0
        # where the world may have changed under the plan, a grasp that fails is not tried again blindly: the
        # scene is read afresh first
        params = ExecuteParams(final_settle_steps=0, max_attempts=1 if self.strict else ExecuteParams.max_attempts)
        log = execute(self.world, self.arm, plan, params, go_home=False, on_step=on_step, stop=stop,
                      watch=_Watch(self))
        self.world.step(ExecuteParams().final_settle_steps)
        frames = self.clock.t.get("frames", 0.0) - frames0
        self.clock.add("execute", time.perf_counter() - t0 - frames)
        if log.stopped and log.stopped != "replan":
            raise Interrupted(log.stopped)


class _Watch:
    """Tells the run's fault injector when a move and its carry begin (nothing happens without faults)."""

    def __init__(self, run: _Run) -> None:
        self.run = run

    def before(self, step: PickPlace) -> str:
        run = self.run
        if run.injector is not None:
            run.injector.before_move(len(run.moves))
        # the round's first move follows a fresh reading; a run told to expect faults looks again all the same
        if not run.strict or not (run.moves_this_round or run.cfg.faults):
            return ""
        why = run.still_as_planned(step, run.later(step))
        if why:
            run.notice("reading", f"before move {len(run.moves) + 1}: {why}")
            run.replan = True
            return "replan"
        return ""

    def carrying(self, step: PickPlace, arm: Arm) -> None:
        if self.run.injector is not None:
            self.run.injector.carrying(len(self.run.moves), arm)


ASIDE_TURN = 0.4  # rad about the base: how far the arm swings aside for a look at the spots it hid
PICK_MOVED = 0.015  # m, an object seen this far from its pick point has moved since the plan was made
HIDDEN_ABOVE = 0.015  # m above the scene's tallest kind: something this high over a spot (the arm) hides it


HIDDEN_RADIUS = 0.04  # m, around a spot: the arm above any of it may hide or cut the object standing there
VIEW_RADIUS = 0.015  # m, around a slot's centre: the parked arm over any of it hides part of what stands there


def clearing_slot(slots: Sequence[Slot], free: list[tuple[float, int]], lying_xy: tuple[float, float],
                  out_of_the_way: Callable[[int], bool]) -> int | None:
    """Where an object in the way of gripping a lying one goes, among `free` (distance from the object, slot
    index), nearest first: the nearest at least CLEAR_DISTANCE from the lying object that may keep it; else (a
    crowded tray) the nearest for which `out_of_the_way` holds, a slot that must end empty (a staging cell,
    which a repair round empties again) last; None when there is none."""
    far = [k for _, k in free if math.dist(slots[k].pos[:2], lying_xy) >= CLEAR_DISTANCE and not slots[k].keep_empty]
    if far:
        return far[0]
    near = sorted(free, key=lambda c: (slots[c[1]].keep_empty, c))
    return next((k for _, k in near if out_of_the_way(k)), None)


def _seen(pieces: Pieces) -> list[tuple[float, float]]:
    """Where every object of a reading stands, typed or not."""
    return [p.xy for p in pieces.pieces] + [u.xy for u in pieces.unknown]


def arm_hides(frame: Frame, pieces: Pieces, xyz: tuple[float, float, float], above: float) -> bool:
    """Whether the arm hides a spot in this frame (`pieces` read from it): something more than `above` over the
    spot's samples (`_hidden`), or read as a blob that tall within HIDDEN_RADIUS of it (the arm between the
    samples, which would pass for an unknown object in the spot)."""
    return _hidden(frame, xyz, above) or any(
        u.height > above and math.hypot(u.xy[0] - xyz[0], u.xy[1] - xyz[1]) < HIDDEN_RADIUS for u in pieces.unknown)


def _hidden(frame: Frame, xyz: tuple[float, float, float], above: float, radius: float = HIDDEN_RADIUS) -> bool:
    """Whether the camera's view of a spot (a disc of `radius` around a world point) is blocked by something more
    than `above` over it (the arm: higher than any object)."""
    rim = [(xyz[0] + radius * math.cos(a), xyz[1] + radius * math.sin(a), xyz[2])
           for a in np.linspace(0.0, 2 * math.pi, 12, endpoint=False)]
    pr = project([xyz, *rim], frame.spec)
    h, w = frame.depth.shape
    for (u, v), d in zip(np.rint(pr.uv).astype(int), pr.depth, strict=True):
        if not (0 <= u < w and 0 <= v < h) or frame.depth[v, u] < d - above:
            return True
    return False


def _still_to_do(spec: SceneSpec, pieces: Pieces, stage: Stage, task: Task) -> bool:
    """Whether any perceived piece (in the stage's region, if it has one) still needs a move."""
    pieces = Pieces(pieces.pieces, ())
    try:
        task.plan_problem(pieces, spec, stage)
    except NothingToMove:
        return False
    except PerceptionError:
        return True
    return True


def _in_region(pieces: Pieces, region: Region | None) -> int:
    """How many pieces lie inside `region` (all of them without one)."""
    if region is None:
        return len(pieces.pieces)
    (x0, x1), (y0, y1) = region
    return sum(x0 <= p.xy[0] <= x1 and y0 <= p.xy[1] <= y1 for p in pieces.pieces)


def prepare(config: DemoConfig) -> SceneSpec:
    """The run's scene, sampled from its seed; ValueError (or SceneError) naming the field if it cannot be
    (also when it has more faults than moves, or when the run plans from where objects stand and its method
    cannot)."""
    spec = SCENES[config.demo].sample(np.random.default_rng(Seeds.of(config.seed).scene), config.scene_config())
    fault_plan(config, spec, np.random.default_rng(Seeds.of(config.seed).faults))
    if spec.extras.get("occupancy") and config.method not in REARRANGEMENT_METHODS:
        why = [text for text, on in (("it starts from a position", config.from_position),
                                     (f"it re-sorts {config.resort} object(s)", config.resort),
                                     (f"it meets faults ({config.faults})", config.faults)) if on]
        usable = [m for m in DEMO_METHODS if m in REARRANGEMENT_METHODS]
        raise ValueError(f"method: {config.method!r} cannot plan this run: {' and '.join(why)}, so objects stand "
                         f"on spots other objects may need; use {', '.join(usable[:-1])} or {usable[-1]}")
    return spec


def fault_plan(config: DemoConfig, spec: SceneSpec, rng: np.random.Generator) -> tuple[Fault, ...]:
    """The run's faults at their moments (drawn from `rng`, the faults' seed); () without faults."""
    faults = parse_faults(config.faults)
    return plan_faults(faults, task_of(spec).needed_moves(), rng) if faults else ()


def _injector(run: _Run, config: DemoConfig, rng: np.random.Generator) -> Injector | None:
    faults = fault_plan(config, run.spec, rng)
    if not faults:
        return None
    spec = run.spec
    targets = tuple(s.pos for s in spec.slots if s.type != ANY_TYPE)  # where an intruder may be put down
    wanted = {s.type for s in spec.slots}
    needed = tuple(k for k, ob in enumerate(spec.objects) if ob.type in wanted)
    return Injector(faults, run.world, run.built, rng, tuple(spec.kinds.values()), targets, needed)


def run_demo(config: DemoConfig, on_move: Callback | None = None, frame_sink: Any = None,
             on_stage: Callback | None = None, spec: SceneSpec | None = None,
             disturb: Callable[[World, BuiltScene], None] | None = None,
             stop: StopAsked | None = None, setup: Callable[[World, BuiltScene], None] | None = None) -> DemoResult:
    """Run one demo end to end; never raises for a failed run (the result says what went wrong).

    `on_move(done, total, MoveRecord)` is called after every pick-and-place; `frame_sink` (from
    `arrange.record.FrameSink`) records presentation frames; `on_stage(text)` reports stage changes.
    `spec` replaces the sampled scene (tests: a scene with some objects already in place).
    `disturb(world, built)` acts on the world after the last round, before the final reading (tests of
    the verdict: the final state is then read afresh, with no repair after it). `stop()` is asked between
    moves and rounds; a non-empty answer (the reason, e.g. "SIGINT") ends the run early: what was done is
    verified and reported, `stopped` says why. `setup(world, built)` acts on the world once the scene has
    settled, before the first reading (tests: an object left leaning where the run starts).
    """
    clock = _Clock()
    seeds = Seeds.of(config.seed)
    spec = prepare(config) if spec is None else spec
    say = on_stage or (lambda text: None)
    t_all = time.perf_counter()
    world = frame_sink.world() if frame_sink is not None else World()
    error = ""
    stopped = ""
    try:
        t0 = time.perf_counter()
        built = build(world, spec)
        arm = Arm(world)
        world.step(SCENE_SETTLE_STEPS)
        if setup is not None:
            setup(world, built)
        clock.add("setup", time.perf_counter() - t0)
        if frame_sink is not None:
            frame_sink.attach(world, clock)
        run = _Run(config, spec, world, built, arm, seeds, on_move, clock, stop)
        run.injector = _injector(run, config, np.random.default_rng(seeds.faults))
        run.park()
        try:
            _run_stages(run, say)
        except Interrupted as e:
            stopped = str(e)
            error = f"stopped by {stopped} after {len(run.moves)} move(s)"
            run.last = None  # read the state as it is now
        except (PerceptionError, PlanError, RuntimeError, ValueError) as e:
            error = f"{type(e).__name__}: {e}"
        pieces_found = run.found
        if disturb is not None:
            disturb(world, built)
            world.step(SCENE_SETTLE_STEPS)
            run.last = None
        say("verify")
        t0 = time.perf_counter()
        final = run.last
        if final is None:
            run.park()
            final = run.perceive()
        extras = run.injector.extras if run.injector is not None else []
        verdict = verify.verify(world, built, final, run.task, extras)
        objects = verify.objects_final(world, built, extras)
        errors = verify.slot_errors(world, built)
        clock.add("verify", time.perf_counter() - t0)
        frames = frame_sink.count if frame_sink is not None else 0
    finally:
        world.close()
    clock.add("total", time.perf_counter() - t_all)
    return DemoResult(config, spec, tuple(run.rounds), tuple(run.moves), verdict, objects, errors,
                      {k: round(v, 3) for k, v in clock.t.items()}, pieces_found, error, frames,
                      {"warnings": list(run.warnings), "notices": [n.__dict__ for n in run.notices]}, stopped,
                      _fault_reports(run, verdict is not None and verdict.correct))


def _fault_reports(run: _Run, correct: bool) -> tuple[FaultReport, ...]:
    """Each injected fault beside the first thing the loop noticed after it (a refused frame for a spoiled one,
    a move gone wrong for a slip, anything for the others) and what came of it."""
    if run.injector is None:
        return ()
    out = []
    for d in run.injector.done:
        kinds = {"blind": ("frame",), "slip": ("move",)}.get(d.fault.kind, ("move", "reading", "frame"))
        seen = None
        if d.applied:  # a fault the injector could not apply left the world as it was: what follows is not its doing
            seen = next((n for n in run.notices if n.kind in kinds and n.sim_time >= d.sim_time), None)
        if not d.applied:
            handled = "nothing to handle: not applied"
        elif seen is None:
            handled = "no effect on the target was seen" if correct else "not noticed"
        elif seen.kind == "frame":
            handled = "the frame was taken again"
        elif seen.kind == "move":
            handled = "the round stopped there; the scene was read again and the rest re-planned"
        else:
            handled = "a repair round re-planned from the scene as perceived"
        if d.fault.kind == "steal" and not correct:
            handled += "; the target could not be reached: the verdict names what is missing"
        out.append(FaultReport(d.fault.kind, d.moves_done, round(d.sim_time, 3), d.object, d.type, d.note, seen,
                               handled, d.applied))
    return tuple(out)


def _run_stages(run: _Run, say: Callback) -> None:
    """Per stage of the task (the whole scene, or one belt stop): present it, perceive, solve, execute, then
    repair rounds while the reading shows work left. Counts in `run.found` the pieces perception found to work
    on, before the stage plans (a reading with nothing to move counts too)."""
    stages = run.task.stages()
    for stage in stages:
        prefix = f"group {stage.section}: " if run.task.by_section() else ""
        if stage.present:
            say(f"belt: group {stage.section}")
            run.last = None
            t0 = time.perf_counter()
            belt.present(run.world, run.built, stage.section)
            run.clock.add("belt", time.perf_counter() - t0)
        say(f"{prefix}perceive")
        pieces = run.perceive()
        run.found += _in_region(pieces, stage.region)
        _stage_rounds(run, stage, stage is stages[-1], pieces, prefix, say)


def _stage_rounds(run: _Run, stage: Stage, last: bool, pieces: Pieces, prefix: str, say: Callback) -> None:
    """The main round of one stage and its repair rounds (one more per fault the run may meet)."""
    extra = run.injector.faults if run.injector is not None else ()
    for rnd in range(run.cfg.repair_rounds + 1 + len(extra)):
        run.check_stop()
        plan_spec = run.usable_spec(without_filled=stage.fresh_slots and not run.strict)
        if rnd > 0 and run.strict and any(u.lying is not None or u.upside_down for u in pieces.unknown):
            say(f"{prefix}stand up")
            pieces = run.stand_up(pieces, rnd, stage.section)
        if rnd > 0:
            pieces = run.reseat(pieces, rnd, stage.section)
            reading = run.task.read(pieces)
            if (last and reading.correct) or not _still_to_do(plan_spec, run.for_plan(pieces), stage, run.task):
                if last and not reading.correct and run.injector is not None:
                    run.notice("reading", "; ".join(reading.problems[:3]) + " (nothing the arm can do about it)")
                break
            if not run.replan:
                run.notice("reading", "; ".join(reading.problems[:3]) or "objects still to move")
            say(f"{prefix}repair round {rnd}")
            if not run.strict:  # unknown blobs (a fallen object) stay in the verdict; strict plans go around them
                pieces = Pieces(pieces.pieces, ())
        try:
            pp = run.task.plan_problem(run.for_plan(pieces), plan_spec, stage)
        except UnknownObjects as e:
            if stage.waits:
                raise
            # the belt will not wait: move what is known, leave the blob (the verdict reports it)
            run.warnings.append(f"group {stage.section}: {e}")
            pieces = Pieces(pieces.pieces, ())
            pp = run.task.plan_problem(pieces, plan_spec, stage)
        run.warnings += [n for n in pp.notes if n not in run.warnings]
        say(f"{prefix}solve")
        rec = run.solve_round(rnd, stage.section, pp, _in_region(pieces, stage.region), plan_spec)
        say(f"{prefix}execute")
        total = run.task.needed_moves() if rnd == 0 else len(run.moves) + len(rec.solution.tour)
        run.execute_round(rec, pp, total, plan_spec)
        run.park()
        pieces = run.perceive()
        run.last = pieces
