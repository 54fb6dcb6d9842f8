"""The data of a scene: object kinds, slots (squares, compartments), objects, fixtures and the scene spec.

A `SceneSpec` is pure data (no simulator): what lies where, which slots exist and which
type each takes. `SceneSpec.problem` turns item positions (from perception, or from the
spec itself in tests) into an `arrange-problem/1` `Problem` whose placeholders are the slots.
Loading a spec into a world is the simulator's side (`arrange.sim.scene.build`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from arrange.problem import ANY_TYPE, Item, Placeholder, Problem

REST_XY: tuple[float, float] = (0.25, 0.0)  # the tool's rest point, start and end of every tour

Vec3 = tuple[float, float, float]
Color = tuple[float, float, float]


@dataclass(frozen=True)
class Part:
    """One collision primitive of an object: a cylinder (radius) or a box (sx, sy), from z0 to z1."""

    shape: str  # "cylinder" | "box" | "hexagon"
    z0: float
    z1: float
    radius: float = 0.0
    sx: float = 0.0
    sy: float = 0.0
    density: float = 1.0  # relative; the object's mass is shared by volume x density

    @property
    def volume(self) -> float:
        h = self.z1 - self.z0
        if self.shape == "cylinder":
            return math.pi * self.radius**2 * h
        if self.shape == "hexagon":  # radius = circumradius
            return 1.5 * math.sqrt(3.0) * self.radius**2 * h
        return self.sx * self.sy * h


@dataclass(frozen=True)
class ObjectKind:
    """One kind of object (a chess piece type, a packing class) with the numbers a grasp needs.

    `height`: top of the object above its base (m). `width`: its size across the fingers at
    `grasp_z` (m). `grasp_z`: height above the base at which to close the fingers.
    `base_width`: diameter of the circle that holds its footprint (for spacing and slots).
    `max_width`: the widest horizontal extent anywhere on the object (how far to open before
    descending over it). `width` holds when the fingers close along the object's local x axis
    (its yaw); `yaw_period` (rad) is the turn after which the shape repeats (pi/2 for a cube,
    pi/3 for a hexagonal prism), 0 when any closing direction gives the same width. `parts` are its
    collision primitives (planning keeps the gripper clear of them; perception finds its yaw from them).
    """

    type: str
    urdf: str  # path relative to assets/
    height: float
    width: float
    grasp_z: float
    color: Color
    base_width: float = 0.0
    max_width: float = 0.0
    mass: float = 0.0
    yaw_period: float = 0.0
    label: str = ""
    parts: tuple[Part, ...] = ()  # the collision primitives, base at z = 0 (empty: one cylinder bounds it)

    @property
    def symmetric(self) -> bool:
        """True if every closing direction gives the same grasp width (solids of revolution)."""
        return self.yaw_period == 0.0

    @property
    def rest_axes(self) -> tuple[tuple[float, float, float], ...]:
        """The body axes that, pointing up, make the object look and stand exactly as on its base: +z always;
        -z too when every part spans the whole height (a prism's two ends are alike); the four side axes too
        for a cube (a single box as wide and deep as it is tall). A chess piece has only +z."""
        axes: list[tuple[float, float, float]] = [(0.0, 0.0, 1.0)]
        if self.parts and all(abs(q.z0) < 1e-9 and abs(q.z1 - self.height) < 1e-9 for q in self.parts):
            axes.append((0.0, 0.0, -1.0))
            q = self.parts[0]
            if len(self.parts) == 1 and q.shape == "box" and abs(q.sx - q.sy) < 1e-9 and abs(q.sx - self.height) < 1e-9:
                axes += [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)]
        return tuple(axes)

    def __post_init__(self) -> None:
        if not self.type:
            raise ValueError("ObjectKind.type: expected a non-empty type name")
        for name in ("height", "width"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0 < v < 0.5):
                raise ValueError(f"ObjectKind({self.type}).{name}: expected 0 < {name} < 0.5 m, got {v!r}")
        if not (0 < self.grasp_z <= self.height):
            raise ValueError(f"ObjectKind({self.type}).grasp_z: expected 0 < grasp_z <= height, got {self.grasp_z!r}")
        if not (0.0 <= self.yaw_period <= 2 * math.pi):
            raise ValueError(f"ObjectKind({self.type}).yaw_period: expected 0 .. 2 pi, got {self.yaw_period!r}")
        if len(self.color) != 3 or not all(0.0 <= c <= 1.0 for c in self.color):
            raise ValueError(f"ObjectKind({self.type}).color: expected 3 values in 0..1, got {self.color!r}")


@dataclass(frozen=True)
class Slot:
    """A placeholder: a chess square, a tray compartment or a storage spot that takes one object of `type`
    (any object for type "*").

    `pos` is the centre of the surface an object stands on (world frame, m); `size` the inner
    size along x and y (m). `fill`: must hold an object at the end (a target square of a rearrangement);
    `keep_empty`: may hold one for a while only (a buffer square, a staging spot).
    """

    name: str
    type: str
    pos: Vec3
    size: tuple[float, float]
    fill: bool = False
    keep_empty: bool = False

    def covers(self, xy: Sequence[float], margin: float = 0.0) -> bool:
        """The point (x, y) lies within the inner area, grown by `margin` on every side."""
        return (abs(xy[0] - self.pos[0]) <= self.size[0] / 2 + margin
                and abs(xy[1] - self.pos[1]) <= self.size[1] / 2 + margin)


@dataclass(frozen=True)
class SceneObject:
    """An object of the scene: its kind, the centre of its base (world frame, m) and yaw (rad).

    For the conveyor, `pos` is where the object stands while its `section` is in the pick
    window; it starts further up the belt (see `arrange.scenes.conveyor`).
    """

    type: str
    pos: Vec3
    yaw: float = 0.0
    section: int = 0


@dataclass(frozen=True)
class Fixture:
    """A fixed (or jointed) body of the scene: a board, a tray compartment, the belt."""

    name: str
    urdf: str  # path relative to assets/
    pos: Vec3
    yaw: float = 0.0
    fixed: bool = True


@dataclass(frozen=True)
class SceneSpec:
    """A sampled scene: objects, slots, kinds and fixtures, plus what the target is.

    `target` is the FEN placement for chess and "" otherwise; `extras` holds scene-specific
    numbers (for the conveyor: belt pitch, window, travel), all plain data.
    """

    name: str
    objects: tuple[SceneObject, ...]
    slots: tuple[Slot, ...]
    kinds: Mapping[str, ObjectKind]
    seed: int
    fixtures: tuple[Fixture, ...] = ()
    target: str = ""
    start: tuple[float, float] = REST_XY
    end: tuple[float, float] = REST_XY
    extras: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "kinds", MappingProxyType(dict(self.kinds)))
        object.__setattr__(self, "extras", MappingProxyType(dict(self.extras)))
        for k, ob in enumerate(self.objects):
            if ob.type not in self.kinds:
                raise ValueError(f"objects[{k}].type: {ob.type!r} is not one of the kinds {sorted(self.kinds)}")
        for k, sl in enumerate(self.slots):
            if sl.type not in self.kinds and sl.type != ANY_TYPE:
                raise ValueError(f"slots[{k}].type: {sl.type!r} is not one of the kinds {sorted(self.kinds)} nor "
                                 f"{ANY_TYPE!r}")
        names = [s.name for s in self.slots]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"slots: duplicate slot names {dup}")

    def __getstate__(self) -> dict[str, Any]:
        """Pickle support (mappingproxy itself cannot be pickled): plain dicts go over the wire."""
        state = dict(self.__dict__)
        state["kinds"] = dict(self.kinds)
        state["extras"] = dict(self.extras)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k, v in state.items():
            object.__setattr__(self, k, MappingProxyType(v) if k in ("kinds", "extras") else v)

    # --- views -----------------------------------------------------------
    @property
    def sections(self) -> tuple[int, ...]:
        """The distinct sections of the objects, in order."""
        return tuple(sorted({ob.section for ob in self.objects}))

    def slot_index(self, name: str) -> int:
        """Index of the slot called `name` (e.g. "e1"); ValueError naming it if absent."""
        for k, sl in enumerate(self.slots):
            if sl.name == name:
                return k
        raise ValueError(f"slot name: {name!r} is not a slot of scene {self.name!r}")

    def kind_of(self, k: int) -> ObjectKind:
        """The kind of object `k`."""
        return self.kinds[self.objects[k].type]

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain JSON-ready data (for manifests and reports)."""
        return {
            "name": self.name,
            "seed": self.seed,
            "target": self.target,
            "start": list(self.start),
            "end": list(self.end),
            "objects": [{"type": o.type, "pos": list(o.pos), "yaw": o.yaw, "section": o.section} for o in self.objects],
            "placeholders": [{"name": s.name, "pos": list(s.pos), "type": s.type, "size": list(s.size)}
                             for s in self.slots],
            "fixtures": [{"name": f.name, "urdf": f.urdf, "pos": list(f.pos), "yaw": f.yaw} for f in self.fixtures],
            "kinds": {t: {"urdf": k.urdf, "height": k.height, "width": k.width, "grasp_z": k.grasp_z,
                          "color": list(k.color), "label": k.label} for t, k in self.kinds.items()},
            "extras": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.extras.items()},
        }

    # --- problems --------------------------------------------------------
    def problem(
        self,
        item_xy: Sequence[Sequence[float]],
        item_types: Sequence[str],
        item_sections: Sequence[int] | None = None,
        slot_indices: Sequence[int] | None = None,
        name: str | None = None,
    ) -> Problem:
        """An `arrange-problem/1` problem: the given items, the slots as placeholders, start/end at rest.

        Placeholder k is `slots[slot_indices[k]]` (all slots, in order, by default); give a subset
        to leave out slots that are already filled (the conveyor's later sections).
        """
        if len(item_xy) != len(item_types):
            raise ValueError(f"item_types: expected {len(item_xy)} types (one per item), got {len(item_types)}")
        if item_sections is not None and len(item_sections) != len(item_xy):
            raise ValueError(f"item_sections: expected {len(item_xy)} sections, got {len(item_sections)}")
        items = []
        for k, (xy, t) in enumerate(zip(item_xy, item_types, strict=True)):
            if len(xy) < 2 or not all(math.isfinite(float(c)) for c in xy[:2]):
                raise ValueError(f"item_xy[{k}]: expected a finite (x, y), got {xy!r}")
            if t not in self.kinds:
                raise ValueError(f"item_types[{k}]: {t!r} is not one of the kinds {sorted(self.kinds)}")
            sec = 0 if item_sections is None else int(item_sections[k])
            items.append(Item((float(xy[0]), float(xy[1])), t, sec))
        idx = range(len(self.slots)) if slot_indices is None else list(slot_indices)
        phs = []
        for k in idx:
            if not (0 <= k < len(self.slots)):
                raise ValueError(f"slot_indices: {k!r} is not a slot index (0..{len(self.slots) - 1})")
            sl = self.slots[k]
            phs.append(Placeholder((sl.pos[0], sl.pos[1]), sl.type, sl.fill, sl.keep_empty))
        return Problem(tuple(items), tuple(phs), self.start, self.end, self.name if name is None else name)

    def nominal_problem(self, section: int | None = None) -> Problem:
        """The problem with the spec's own object positions (tests, benchmarks; not perception).

        With `section` only that section's objects are items, all slots stay placeholders.
        """
        obs = [ob for ob in self.objects if section is None or ob.section == section]
        if not obs:
            raise ValueError(f"section: scene {self.name!r} has no objects in section {section!r}")
        return self.problem(
            [ob.pos[:2] for ob in obs], [ob.type for ob in obs], [ob.section for ob in obs]
        )


@dataclass(frozen=True)
class ObjectPose:
    """Ground truth pose of one object: base centre (m), yaw (rad), tilt from upright (rad).

    For a kind with several rest axes (`ObjectKind.rest_axes`) the pose is that of the equivalent resting pose
    nearest upright: a cylinder on its top face has its base centre there and tilt about 0."""

    pos: Vec3
    orn: tuple[float, float, float, float]
    yaw: float
    tilt: float

    @property
    def upright(self) -> bool:
        """Standing on its base: tilt below 10 degrees."""
        return self.tilt < math.radians(10.0)
