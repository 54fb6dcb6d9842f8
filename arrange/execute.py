"""Run a `Plan` on the simulated arm: transits (to park and back), and per pick-and-place step approach,
descend, grip, lift, carry, lower, release, retreat.

Objects are held by finger friction only (no constraints, nothing is teleported). Whether a
grasp holds is judged from the finger gap alone (no simulator ground truth): closed on nothing,
the fingers meet; holding an object, they stop at about its width. A failed grasp is retried a
bounded number of times; an object that cannot be brought down at its slot is put back where it
was picked. Every step gets a typed outcome and, when it did not end placed, a typed failure.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Literal, Protocol

import numpy as np

from arrange.plan import PickPlace, Plan, Transit
from arrange.sim.arm import Arm, MoveResult, down_matrix
from arrange.sim.world import World
from arrange.standup import StandUp

Outcome = Literal["placed", "grasped", "reached", "dropped", "ik_failure"]
OUTCOMES: tuple[str, ...] = ("placed", "grasped", "reached", "dropped", "ik_failure")
REACH_STEPS = 12  # IK steps from a grip near the arm's base up to the travel height, following one elbow branch


class Failure(Enum):
    """Why a pick-and-place step did not end placed."""

    NONE = "none"
    NO_IK_ABOVE_PICK = "no IK above the pick point"
    NO_IK_GRASP = "no IK at the grasp pose"
    GRASP_NOT_HELD = "the grasp did not hold after lifting"
    PICK_OBSTRUCTED = "the fingers met something above the grasp height: the object is not where it was seen"
    NO_IK_CARRY = "no IK on the way to the slot; put back"
    DROPPED_CARRYING = "the finger gap closed while carrying"
    NO_IK_PLACE = "no IK at the place pose; put back"
    PLACE_OBSTRUCTED = "something stands on the slot: the object stopped above it; put back"
    DROPPED_LOWERING = "the finger gap closed while lowering"
    RELEASE_STUCK = "the fingers did not let go at the slot"

    @property
    def slot_unusable(self) -> bool:
        """The arm found no way into (or out of) the slot: a later round should use another one."""
        return self in (Failure.NO_IK_CARRY, Failure.NO_IK_PLACE, Failure.RELEASE_STUCK)


class StepWatch(Protocol):
    """Who is told when a step begins and when its carry begins (fault injection acts at these moments); a step
    goes ahead only when `before` answers "" (else its answer says why the run stops there)."""

    def before(self, step: PickPlace) -> str: ...

    def carrying(self, step: PickPlace, arm: Arm) -> None: ...


@dataclass(frozen=True)
class ExecuteParams:
    """Tunables of execution: speeds (m/s), grasp checks, retries and small offsets (m)."""

    transit_speed: float = 1.0  # empty and carrying moves at travel height
    approach_speed: float = 0.35  # descending to grip and lifting (faster short lines lag, and take
    place_speed: float = 0.3  # lowering onto the slot                 as long once they have settled)
    # rising out of a slot: a short line's acceleration is what loads the motors, and far from the base a faster
    # one saturates them and the tool leaves its vertical path by 1-2 cm while the fingers are still beside the
    # object just put down (they knock it over); at this speed the tool stays within a millimetre everywhere
    retreat_speed: float = 0.35
    place_gap: float = 0.002  # m, object base above the slot surface when released
    hold_fraction: float = 0.5  # held if the finger gap stays above this fraction of the expected width
    min_hold_gap: float = 0.004  # m, and above this absolute gap
    slip_tolerance: float = 0.003  # m, the gap may shrink this much between closing and lifting
    max_attempts: int = 3  # grasp attempts per step
    grip_settle_steps: int = 6  # steps to let the squeeze build before lifting
    release_settle_steps: int = 4
    release_tolerance: float = 0.003  # m, the gap must come this close to the release width
    obstructed: float = 0.01  # m, a held object stopping this far above its place pose: something is there
    # m, lowering onto the slot stops once the tool lags its commanded height this far (at most 1.9 mm in the
    # demos' free lowerings): pressing on past a first contact tilts the object in the grip, and put back
    # tilted it falls over
    place_stop_lag: float = 0.003
    flat_without_anchor: bool = False  # grip flat faces without friction anchors (no lock risk, but they creep)
    release_retries: int = 3  # attempts to free fingers locked on the object
    release_wiggle: float = 0.08  # rad, wrist turn used to break a locked contact
    final_settle_steps: int = 30  # after the last step, before returning

    def __post_init__(self) -> None:
        for name in ("transit_speed", "approach_speed", "place_speed", "retreat_speed", "hold_fraction",
                     "place_stop_lag"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"{name}: expected a positive number, got {v!r}")
        for name in ("place_gap", "min_hold_gap", "slip_tolerance", "release_tolerance", "release_wiggle",
                     "obstructed"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"{name}: expected a non-negative length in m, got {v!r}")
        if not (isinstance(self.max_attempts, int) and 1 <= self.max_attempts <= 10):
            raise ValueError(f"max_attempts: expected an integer in 1..10, got {self.max_attempts!r}")
        for name in ("grip_settle_steps", "release_settle_steps", "final_settle_steps", "release_retries"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 0 <= v <= 10000):
                raise ValueError(f"{name}: expected an integer in 0..10000, got {v!r}")


@dataclass(frozen=True)
class StepLog:
    """What happened in one pick-and-place step.

    `outcome`: placed (released at its slot), grasped (still held: the fingers did not let go),
    reached (got to the object but no grasp held after all attempts), dropped (lost while carrying),
    ik_failure (a pose on the way could not be reached; a held object was put back where it was picked).
    `failure` says why, typed; `message` is the same for people. `grip_gap`/`lift_gap`: finger gap after
    closing and after lifting on the last attempt (m).
    """

    index: int
    item: int
    placeholder: int
    outcome: Outcome
    attempts: int
    steps: int
    sim_seconds: float
    grip_gap: float
    lift_gap: float
    carry_gap: float
    max_ik_error: float
    failure: Failure = Failure.NONE
    message: str = ""


@dataclass(frozen=True)
class ExecutionLog:
    """The log of a plan's run: one `StepLog` per pick-and-place step run, totals of steps and simulated time;
    `stopped` names why the run stopped before its last step ("" when it ran to the end)."""

    steps: tuple[StepLog, ...]
    total_steps: int
    sim_seconds: float
    stopped: str = ""

    @property
    def counts(self) -> dict[str, int]:
        """How many steps ended with each outcome."""
        out = dict.fromkeys(OUTCOMES, 0)
        for s in self.steps:
            out[s.outcome] += 1
        return out

    @property
    def all_placed(self) -> bool:
        return all(s.outcome == "placed" for s in self.steps)


class _Tally:
    """Counts physics steps and the worst IK error of the motions of one step."""

    def __init__(self) -> None:
        self.steps = 0
        self.ik = 0.0

    def add(self, r: MoveResult) -> MoveResult:
        self.steps += r.steps
        self.ik = max(self.ik, r.max_ik_error)
        return r


def execute(world: World, arm: Arm, plan: Plan, params: ExecuteParams | None = None,
            go_home: bool = True, on_step: Callable[[PickPlace, StepLog], None] | None = None,
            stop: Callable[[], str] | None = None, watch: StepWatch | None = None) -> ExecutionLog:
    """Carry out every step of `plan` in order with `arm` in `world`; return the typed log.

    `on_step(step, log)` is called after each pick-and-place; `stop()` is asked before each one, and a
    non-empty answer (the reason) ends the run there (the arm then holds nothing); `watch` is told when each
    step and each carry begins.
    """
    prm = params or ExecuteParams()
    t0, s0 = world.sim_time, world.steps
    logs = []
    stopped = ""
    for st in plan.steps:
        if isinstance(st, Transit):
            run_transit(world, arm, st)
            continue
        stopped = stop() if stop is not None else ""
        if stopped:
            break
        if watch is not None:
            stopped = watch.before(st)
            if stopped:
                break
        log = _run_step(world, arm, plan, st, prm, watch)
        logs.append(log)
        if on_step is not None:
            on_step(st, log)
    if go_home and not stopped:
        arm.move_line(plan.end, speed=prm.transit_speed, settle=False, arc=True)
    world.step(prm.final_settle_steps)
    return ExecutionLog(tuple(logs), world.steps - s0, world.sim_time - t0, stopped)


def run_transit(world: World, arm: Arm, tr: Transit) -> None:
    """Move the empty hand through the transit's waypoints along arcs about the base, then let things settle."""
    for wp, yaw in zip(tr.waypoints, tr.yaws, strict=True):
        arm.move_line(wp, yaw, speed=tr.speed, settle=False, arc=True)
    world.step(tr.settle_steps)


def _above_in_reach_of(arm: Arm, grip: tuple[float, float, float], travel: float,
                       yaws: tuple[float, ...]) -> float | None:
    """Near the arm's base the posture above an object may belong to an elbow branch that cannot go down to it
    although a grip there is reachable. For each closing direction in turn: find the grip posture (from
    scattered starts), follow its branch up to `travel` and go there in joint space; returns that direction,
    or None when none has such a branch."""
    for yaw in yaws:
        down = arm.ik_pose(grip, down_matrix(yaw))
        if not down.ok:
            continue
        q = np.asarray(down.q)
        for z in np.linspace(grip[2], travel, REACH_STEPS + 1)[1:]:
            up = arm.ik((grip[0], grip[1], float(z)), yaw, seed=q)
            if not up.ok:
                break
            q = np.asarray(up.q)
        else:
            arm.move_joints(q)
            return yaw
    return None


def _held(gap: float, st: PickPlace, prm: ExecuteParams) -> bool:
    return gap > max(prm.min_hold_gap, prm.hold_fraction * st.grasp_width)


class _Step:
    """One pick-and-place under way: its motions tallied, the grip's closing direction, the grasp attempts so far
    and the finger gaps measured at grip, lift and carry, which its log reports."""

    def __init__(self, world: World, arm: Arm, plan: Plan, st: PickPlace, prm: ExecuteParams) -> None:
        self.world, self.arm, self.st, self.prm = world, arm, st, prm
        self.t0, self.s0 = world.sim_time, world.steps
        self.tally = _Tally()
        self.grip_z = st.pick[2] + st.grasp_z
        self.travel = st.travel_z if st.travel_z > 0 else plan.travel_z
        self.pick_yaw = st.pick_yaw
        # closing directions to try where the arm's reach is in question: a flat-faced object's and a quarter turn
        # from it (the retries' other grip), six for a round one
        self.turns = (0.0, 0.5 * math.pi) if st.flat_faces else tuple(k * math.pi / 6 for k in range(6))
        self.attempts = 0
        self.grip_gap = self.lift_gap = self.carry_gap = 0.0

    def log(self, outcome: Outcome, failure: Failure = Failure.NONE, where: str = "") -> StepLog:
        msg = "" if failure is Failure.NONE else failure.value + (f" ({where})" if where else "")
        return StepLog(self.st.index, self.st.item, self.st.placeholder, outcome, self.attempts,
                       self.world.steps - self.s0, self.world.sim_time - self.t0, self.grip_gap, self.lift_gap,
                       self.carry_gap, self.tally.ik, failure, msg)

    def line(self, to: tuple[float, float, float], yaw: float | None = None, *, speed: float, settle: bool = True,
             arc: bool = False, stop_lag: float | None = None) -> MoveResult:
        """A tallied straight-line move of the tool (`Arm.move_line`)."""
        return self.tally.add(self.arm.move_line(to, yaw, speed=speed, settle=settle, arc=arc, stop_lag=stop_lag))

    def put_back(self) -> None:
        """Carry the held object back above its pick point at travel height and set it down there."""
        px, py, _ = self.st.pick
        self.line((px, py, self.travel), self.pick_yaw, speed=self.prm.transit_speed, settle=False, arc=True)
        self.set_down_at_pick()

    def set_down_at_pick(self) -> None:
        """From above its pick point: lower the held object there, let go and rise to travel height."""
        px, py, _ = self.st.pick
        prm = self.prm
        self.line((px, py, self.grip_z + prm.place_gap), speed=prm.place_speed)
        self.arm.grip(self.st.release_width, min_steps=prm.release_settle_steps)
        self.line((px, py, self.travel), speed=prm.retreat_speed, settle=False)


def _run_step(world: World, arm: Arm, plan: Plan, st: PickPlace, prm: ExecuteParams,
              watch: StepWatch | None = None) -> StepLog:
    """Go above the object, grasp and lift it (retrying), carry it to its slot, lower it and let go."""
    step = _Step(world, arm, plan, st, prm)
    failed = _go_above_pick(step) or _grasp(step)
    if failed is not None:
        return failed
    if watch is not None:
        watch.carrying(st, arm)
    return _carry_and_place(step)


def _go_above_pick(step: _Step) -> StepLog | None:
    """Travel above the pick point with the fingers opening; None when there, else the failure's log."""
    arm, st, prm = step.arm, step.st, step.prm
    px, py, _ = st.pick
    arm.set_fingers(st.open_width)
    r = step.line((px, py, step.travel), step.pick_yaw, speed=prm.transit_speed, settle=False, arc=True)
    if not r.ik_failures:
        return None
    # near the arm's base the line there may leave the reachable postures although its end is reachable (with
    # this closing direction or the one a quarter turn away): go there in joint space
    for yaw in (st.pick_yaw, st.pick_yaw + 0.5 * math.pi):
        step.pick_yaw = yaw
        ik = arm.ik((px, py, step.travel), yaw)
        if ik.ok:
            arm.move_joints(ik.q)
            return None
    found = _above_in_reach_of(arm, (px, py, step.grip_z), step.travel, tuple(st.pick_yaw + t for t in step.turns))
    if found is None:
        return step.log("ik_failure", Failure.NO_IK_ABOVE_PICK, f"{st.pick[:2]}")
    step.pick_yaw = found
    return None


def _grasp(step: _Step) -> StepLog | None:
    """Down, close, lift, and check by the finger gap that the object came along, up to `max_attempts` times
    (each retry a quarter turn from the last); None when it is held above its pick point, else the failure's log."""
    arm, st, prm = step.arm, step.st, step.prm
    px, py, _ = st.pick
    for attempt in range(prm.max_attempts):
        step.attempts = attempt + 1
        yaw = step.pick_yaw if attempt == 0 else step.pick_yaw + (0.5 * math.pi if attempt % 2 else 0.0)
        if attempt:
            step.line((px, py, step.travel), yaw, speed=prm.approach_speed, settle=False)
        arm.grip(st.open_width)
        # straight down with the wrist as it is: the hand turned to `yaw` at travel height, and asked for the yaw
        # again the arm may pick its other equivalent (a wrist near its limit) and sweep the open fingers through
        # a half turn among the neighbours on the way down
        r = step.line((px, py, step.grip_z), speed=prm.approach_speed)
        if r.ik_failures:
            found = _above_in_reach_of(arm, (px, py, step.grip_z), step.travel, tuple(yaw + t for t in step.turns))
            if found is not None:
                yaw = step.pick_yaw = found
                r = step.line((px, py, step.grip_z), speed=prm.approach_speed)
        if r.ik_failures:
            return step.log("ik_failure", Failure.NO_IK_GRASP, f"{st.pick[:2]} z={step.grip_z:.3f}")
        if not r.reached and arm.tool_pos()[2] > step.grip_z + prm.obstructed:
            step.line((px, py, step.travel), speed=prm.approach_speed, settle=False)
            return step.log("reached", Failure.PICK_OBSTRUCTED, f"{st.pick[:2]}")
        # friction anchors stop round objects creeping in the grip; on flat faces they can lock the pads
        g = arm.grip(0.0, min_steps=prm.grip_settle_steps, anchor=not (st.flat_faces and prm.flat_without_anchor))
        step.grip_gap = g.gap
        if not _held(step.grip_gap, st, prm):
            arm.grip(st.open_width)
            continue
        step.line((px, py, step.travel), speed=prm.approach_speed, settle=False)
        step.lift_gap = arm.finger_gap()
        if _held(step.lift_gap, st, prm) and step.lift_gap > step.grip_gap - prm.slip_tolerance:
            return None
        # slipped out while lifting: open above the pick point and try again
        arm.grip(st.open_width)
    return step.log("reached", Failure.GRASP_NOT_HELD)


def _carry_and_place(step: _Step) -> StepLog:
    """Carry the held object over its slot checking it is still between the fingers, lower it, let go and
    retreat; an object that cannot be brought there goes back where it was picked."""
    arm, st, prm = step.arm, step.st, step.prm
    qx, qy, qz = st.place
    where = st.slot or f"{st.place[:2]}"
    r = step.line((qx, qy, step.travel), st.place_yaw, speed=prm.transit_speed, settle=False, arc=True)
    if r.ik_failures and (above := arm.ik((qx, qy, step.travel), st.place_yaw)).ok:
        # gripped on an elbow branch near the base (see `_above_in_reach_of`) the arc has no IK: joint space
        r = step.tally.add(arm.move_joints(above.q))
    step.carry_gap = arm.finger_gap()
    if r.ik_failures:  # still above the pick point: put the object back where it was and report
        step.set_down_at_pick()
        return step.log("ik_failure", Failure.NO_IK_CARRY, where)
    if not _held(step.carry_gap, st, prm):
        arm.grip(st.open_width)
        return step.log("dropped", Failure.DROPPED_CARRYING)
    r = step.line((qx, qy, qz + st.grasp_z + prm.place_gap), speed=prm.place_speed, stop_lag=prm.place_stop_lag)
    if r.ik_failures:  # still held above the slot: put it back where it was, so that a repair can retry it
        step.put_back()
        return step.log("ik_failure", Failure.NO_IK_PLACE, where)
    if not r.reached and arm.tool_pos()[2] > qz + st.grasp_z + prm.place_gap + prm.obstructed:
        step.line((qx, qy, step.travel), speed=prm.retreat_speed, settle=False)
        step.put_back()
        return step.log("reached", Failure.PLACE_OBSTRUCTED, where)
    step.carry_gap = arm.finger_gap()
    if not _held(step.carry_gap, st, prm):
        arm.grip(st.release_width)
        step.line((qx, qy, step.travel), speed=prm.retreat_speed)
        return step.log("dropped", Failure.DROPPED_LOWERING)
    if not _release(arm, st, prm, step.tally):
        return step.log("grasped", Failure.RELEASE_STUCK, st.slot)
    step.line((qx, qy, step.travel), speed=prm.retreat_speed, settle=False)
    return step.log("placed")


def _release(arm: Arm, st: PickPlace, prm: ExecuteParams, tally: _Tally) -> bool:
    """Open the fingers and check, by the finger gap alone, that they really opened.

    A face-to-face contact can lock the pads on the object; then the fingers open fully and,
    if still stuck, the wrist turns a little to and fro to break the contact (a bounded number of times).
    """
    g = arm.grip(st.release_width, min_steps=prm.release_settle_steps)
    if g.gap >= st.release_width - prm.release_tolerance:
        return True
    for k in range(prm.release_retries):
        # squeeze again without friction anchors (fresh contacts), then open
        arm.grip(0.0, min_steps=prm.grip_settle_steps, anchor=False)
        g = arm.grip(min(0.08, st.open_width + 0.01), min_steps=prm.release_settle_steps, anchor=False)
        if g.gap >= st.release_width - prm.release_tolerance:
            return True
        x, y, z = (float(v) for v in arm.tool_pos())
        turn = prm.release_wiggle * (1 if k % 2 == 0 else -1)
        tally.add(arm.move_line((x, y, z), arm.yaw + turn, speed=prm.place_speed))
    return arm.finger_gap() >= st.release_width - prm.release_tolerance


StandOutcome = Literal["stood", "not_held", "no_ik", "dropped"]


@dataclass(frozen=True)
class StandUpLog:
    """What happened in one stand-up move: `stood` (set down upright at `spot` and let go), `not_held` (the grip
    closed on nothing), `no_ik` (no spot offered could be reached with the hand sideways: put back down where it
    was gripped), `dropped` (lost on the way); `message` says why for people."""

    outcome: StandOutcome
    spot: tuple[float, float] | None
    steps: int
    sim_seconds: float
    message: str = ""


STAND_LIFT = 0.20  # m above the release height: where the tilted hand comes to above its spot, before lowering
STAND_TURN_Z = 0.30  # m, the tool height the held object is lifted to before the hand turns sideways
STAND_SWEEP_Z = 0.105  # m, the turn to (and back from) the sideways hand keeps the hand and the object this
# high: a centimetre over the tallest piece on the board
STAND_RETREAT = 0.08  # m the sideways hand backs off along its fingers after letting go


def run_stand_up(world: World, arm: Arm, st: StandUp, prm: ExecuteParams | None = None) -> StandUpLog:
    """Grip a lying object across its body, lift it, turn the hand sideways with the object's foot down above the
    first reachable spot of `st.spots`, lower it onto the table, let go and back off; the hand ends pointing down
    at travel height. Whether the object was held is judged from the finger gap alone."""
    prm = prm or ExecuteParams()
    t0, s0 = world.sim_time, world.steps

    def log(outcome: StandOutcome, spot: tuple[float, float] | None = None, msg: str = "") -> StandUpLog:
        return StandUpLog(outcome, spot, world.steps - s0, world.sim_time - t0, msg)

    gx, gy, gz = st.grip
    travel = st.travel_z
    arm.set_fingers(st.open_width)
    r = arm.move_line((gx, gy, travel), st.yaw, speed=prm.transit_speed, settle=False, arc=True)
    if r.ik_failures:
        return log("no_ik", None, "no IK above the lying object")
    arm.grip(st.open_width)
    r = arm.move_line((gx, gy, gz), st.yaw, speed=prm.approach_speed)
    if r.ik_failures:
        return log("no_ik", None, "no IK at the grip on the lying object")
    g = arm.grip(0.0, min_steps=prm.grip_settle_steps)
    if g.gap < prm.min_hold_gap:
        arm.grip(st.open_width)
        arm.move_line((gx, gy, travel), speed=prm.retreat_speed, settle=False)
        return log("not_held", None, "the fingers closed on nothing")
    # (a piece on its head, far out, may have no posture that high above it: it rises to travel height only)
    arm.move_line((gx, gy, travel if st.either_way else max(travel, STAND_TURN_Z)), speed=prm.approach_speed,
                  settle=False)
    if arm.finger_gap() < prm.min_hold_gap:
        arm.grip(st.open_width)
        return log("not_held", None, "the object slipped out while lifting")
    # the object's body lies along the tool's x axis, one way or the other: that decides which way the hand turns
    R = arm.fk(arm.q_cmd)[:3, :3]
    sign = 1 if st.axis[0] * R[0, 0] + st.axis[1] * R[1, 0] >= 0 else -1
    up = np.array([0.0, 0.0, 1.0])
    for spot in st.spots:
        if st.either_way:
            sign = spot.side
        elif spot.side != sign:
            continue
        x, y = spot.xy
        if st.either_way and arm.move_line((x, y, max(travel, STAND_TURN_Z)), speed=prm.transit_speed, settle=False,
                                           arc=True).ik_failures:
            continue  # a piece on its head is carried hand down to above the spot first: the turn stays local
        b = math.atan2(y, x)
        d = np.array([-math.sin(b), math.cos(b), 0.0]) * sign  # the fingers' direction, sideways
        xt = sign * up  # the object's body (tool x, signed) upright
        Rt = np.column_stack([xt, np.cross(d, xt), d])
        high = arm.ik_pose((x, y, st.release_z + STAND_LIFT), Rt)
        if not high.ok or arm.joint_path_low(high.q) < STAND_SWEEP_Z:
            continue  # out of reach, or the turn in joint space would sweep the hand or the object low
        keep = arm.q_cmd.copy()
        arm.q_cmd = np.asarray(high.q)
        low = arm.ik_pose((x, y, st.release_z), Rt, tries=0)
        arm.q_cmd = keep
        if not low.ok:
            continue
        arm.move_joints(high.q)
        if arm.finger_gap() < prm.min_hold_gap:
            arm.grip(st.open_width)
            _hand_down(arm, prm)
            return log("dropped", None, "the object fell while the hand turned")
        arm.move_pose((x, y, st.release_z), Rt, speed=prm.place_speed)
        arm.grip(st.open_width, min_steps=prm.release_settle_steps)
        tp = arm.tool_pos()
        back = tp - STAND_RETREAT * d
        arm.move_pose((float(back[0]), float(back[1]), float(back[2])), Rt, speed=prm.retreat_speed)
        arm.move_pose((float(back[0]), float(back[1]), max(travel, STAND_TURN_Z)), Rt, speed=prm.retreat_speed)
        _hand_down(arm, prm)
        return log("stood", (x, y))
    # nowhere to stand it: put it back down where it lay
    arm.move_line((gx, gy, gz + 0.003), speed=prm.place_speed)
    arm.grip(st.open_width, min_steps=prm.release_settle_steps)
    arm.move_line((gx, gy, travel), speed=prm.retreat_speed, settle=False)
    return log("no_ik", None, "no spot offered could be reached with the hand sideways; put back")


def _hand_down(arm: Arm, prm: ExecuteParams) -> None:
    """From wherever the hand points, turn it to point down at the same tool point: in joint space when that
    keeps the hand high, else turning about one axis in place."""
    x, y, z = (float(v) for v in arm.tool_pos())
    ik = arm.ik((x, y, z), math.atan2(y, x))
    if ik.ok and arm.joint_path_low(ik.q) >= STAND_SWEEP_Z:
        arm.move_joints(ik.q)
    else:
        arm.move_pose((x, y, z), down_matrix(math.atan2(y, x)), speed=prm.retreat_speed)
