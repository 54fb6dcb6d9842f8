"""The three scenes (chess, packing, conveyor): `sample(rng, config) -> SceneSpec`, `build(world, spec)`.

`SCENES` maps a scene name to its `Scene` entry (config class, sample, build); the ground-truth
helpers (`object_poses`, `slot_contents`, ...) are for tests and verification only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from arrange.scenes import chess, conveyor, packing
from arrange.scenes.common import (
    LOAD_FLAGS,
    SceneError,
    load_object,
    max_speed,
    object_poses,
    placement_errors,
    slot_contents,
    slot_types,
)
from arrange.scenes.spec import BuiltScene, Fixture, ObjectKind, ObjectPose, SceneObject, SceneSpec, Slot


@dataclass(frozen=True)
class Scene:
    """One entry of `SCENES`: the scene's frozen Config class and its sample/build functions."""

    name: str
    config: type
    sample: Callable[..., SceneSpec]
    build: Callable[..., BuiltScene]


SCENES: dict[str, Scene] = {
    "chess": Scene("chess", chess.Config, chess.sample, chess.build),
    "packing": Scene("packing", packing.Config, packing.sample, packing.build),
    "conveyor": Scene("conveyor", conveyor.Config, conveyor.sample, conveyor.build),
}


def sample(name: str, rng: Any, config: Any = None) -> SceneSpec:
    """Sample scene `name` ("chess", "packing" or "conveyor") with its default or given config."""
    if name not in SCENES:
        raise ValueError(f"scene: expected one of {sorted(SCENES)}, got {name!r}")
    return SCENES[name].sample(rng, config)


__all__ = [
    "SCENES", "Scene", "SceneError", "sample", "BuiltScene", "Fixture", "ObjectKind", "ObjectPose", "SceneObject",
    "SceneSpec", "Slot", "chess", "conveyor", "packing", "max_speed", "object_poses", "placement_errors",
    "slot_contents", "slot_types", "LOAD_FLAGS", "load_object",
]
