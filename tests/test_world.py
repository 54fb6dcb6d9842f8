"""The world: one DIRECT client per world, table at z = 0, loading errors, determinism of twin worlds."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from arrange.execute import execute
from arrange.plan import PickPlace, Plan
from arrange.sim.arm import Arm
from arrange.sim.world import SimError, World, WorldConfig


def _cylinder(world: World, xy: tuple[float, float], r: float = 0.014, h: float = 0.05) -> int:
    c = world.client
    col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=h, physicsClientId=c)
    body = pb.createMultiBody(0.04, col, -1, basePosition=(xy[0], xy[1], h / 2), physicsClientId=c)
    pb.changeDynamics(body, -1, lateralFriction=1.2, spinningFriction=0.003, rollingFriction=0.0002,
                      physicsClientId=c)
    world.allow_sleep(body)
    return body


def test_table_top_at_zero():
    """The table's top face is at z = 0 and covers the workspace; adding it twice gives the same body."""
    with World() as w:
        t = w.add_table()
        assert w.add_table() == t
        lo, hi = pb.getAABB(t, -1, physicsClientId=w.client)
        assert hi[2] == pytest.approx(0.0, abs=1e-3)  # AABB adds a collision margin of about a mm
        assert lo[0] < -0.1 and hi[0] > 0.8 and lo[1] < -0.8 and hi[1] > 0.8
        hit = pb.rayTest((0.5, 0.3, 0.5), (0.5, 0.3, -0.5), physicsClientId=w.client)[0]
        assert hit[0] == t and hit[3][2] == pytest.approx(0.0, abs=1e-9)


def test_objects_rest_on_table():
    """A cylinder dropped on the table settles with its base at z = 0."""
    with World() as w:
        w.add_table()
        b = _cylinder(w, (0.4, 0.2))
        w.step(240)
        pos, _ = pb.getBasePositionAndOrientation(b, physicsClientId=w.client)
        assert pos[2] == pytest.approx(0.025, abs=1e-3)


def test_two_worlds_share_nothing():
    """Bodies and steps in one world do not appear in another, and closing one leaves the other working."""
    w1, w2 = World(), World()
    try:
        assert w1.client != w2.client
        w1.add_table()
        b = _cylinder(w1, (0.4, 0.0))
        assert pb.getNumBodies(physicsClientId=w1.client) == 2
        assert pb.getNumBodies(physicsClientId=w2.client) == 0
        w1.step(10)
        assert w1.steps == 10 and w2.steps == 0 and w2.sim_time == 0.0
        w1.close()
        w2.add_table()
        assert pb.getNumBodies(physicsClientId=w2.client) == 1
        assert b >= 0
    finally:
        w1.close()
        w2.close()


def test_close_disconnects():
    """Leaving the context disconnects the client."""
    with World() as w:
        c = w.client
    assert w.client == -1
    assert not pb.isConnected(physicsClientId=c)


def test_missing_urdf_names_the_file():
    """Loading a missing file raises SimError naming it."""
    with World() as w, pytest.raises(SimError, match="no_such_thing.urdf"):
        w.load_urdf("no_such_thing.urdf")


def test_config_rejects_bad_values():
    """Out-of-range settings are refused with the field's name."""
    with pytest.raises(ValueError, match="time_step"):
        WorldConfig(time_step=0.0)
    with pytest.raises(ValueError, match="solver_iterations"):
        WorldConfig(solver_iterations=0)
    with pytest.raises(ValueError, match="table_x"):
        WorldConfig(table_x=(1.0, 0.0))


def test_step_counts_and_time():
    """`step(n)` advances exactly n fixed steps."""
    with World() as w:
        w.step(24)
        assert w.steps == 24 and w.sim_time == pytest.approx(0.1)


def _twin_run(seed: int) -> list[tuple[float, ...]]:
    """A seeded little scene with one real pick-and-place; returns every body's final pose."""
    rng = np.random.default_rng(seed)
    with World() as w:
        w.add_table()
        arm = Arm(w)
        xy = [(float(rng.uniform(0.35, 0.5)), float(rng.uniform(0.25, 0.35))), (0.45, -0.3)]
        bodies = [_cylinder(w, p) for p in xy]
        w.step(20)
        st = PickPlace(0, 0, 0, "c", 0, (xy[0][0], xy[0][1], 0.0), (0.4, 0.0, 0.0), 0.035, 0.028, 0.045, 0.04,
                       0.05, 0.3, 0.0, 0.05, 0.05, travel_z=0.12)
        execute(w, arm, Plan((st,), 0.12, (0.3, 0.0, 0.25), (0.3, 0.0, 0.25)))
        out = []
        for b in [*bodies, arm.body]:
            pos, orn = pb.getBasePositionAndOrientation(b, physicsClientId=w.client)
            out.append(tuple(pos) + tuple(orn))
        out.append(tuple(s[0] for s in pb.getJointStates(arm.body, list(range(11)), physicsClientId=w.client)))
    return out


def test_twin_worlds_end_in_the_same_state():
    """Two worlds run with the same seed end with every pose equal to 1e-9; another seed differs."""
    a, b = _twin_run(3), _twin_run(3)
    for pa, pb_ in zip(a, b, strict=True):
        assert np.allclose(pa, pb_, atol=1e-9, rtol=0)
    c = _twin_run(4)
    assert not np.allclose(np.concatenate(a[:1]), np.concatenate(c[:1]), atol=1e-6)
    # and the object really moved to the target
    assert math.hypot(a[0][0] - 0.4, a[0][1]) < 0.005
