"""The Panda: URDF forward kinematics, FK-checked IK within limits, bounded lines, coupled force-limited fingers."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from arrange.sim.arm import Arm, ArmParams, Path3, down_matrix, rotation_angle
from arrange.sim.types import joint_infos, link_state
from arrange.sim.world import World


@pytest.fixture(scope="module")
def arm():
    with World() as w:
        w.add_table()
        yield Arm(w)


def test_fk_matches_pybullet(arm):
    """The numpy FK of the URDF chain equals PyBullet's link state of the tool for random joint values."""
    rng = np.random.default_rng(0)
    saved = arm.q()
    try:
        for _ in range(5):
            q = rng.uniform(arm.lower[:7], arm.upper[:7])
            for j, v in zip(arm.arm_joints, q, strict=True):
                pb.resetJointState(arm.body, j, float(v), physicsClientId=arm.client)
            T = arm.fk(q)
            ls = link_state(arm.client, arm.body, arm.tool_link)
            R = np.array(pb.getMatrixFromQuaternion(ls.frame.orn)).reshape(3, 3)
            assert np.allclose(T[:3, 3], ls.frame.pos, atol=1e-6)
            assert rotation_angle(T[:3, :3], R) < 1e-5
    finally:
        arm.reset(tuple(saved), 0.08)


def test_jacobian_matches_finite_differences(arm):
    """The geometric Jacobian's position rows match central differences of the FK."""
    q = np.array([0.3, -0.2, 0.1, -2.0, 0.2, 1.9, 0.5])
    _, J = arm.chain.jacobian(q)
    num = np.zeros((3, 7))
    for i in range(7):
        d = np.zeros(7)
        d[i] = 1e-6
        num[:, i] = (arm.fk(q + d)[:3, 3] - arm.fk(q - d)[:3, 3]) / 2e-6
    assert np.allclose(J[:3], num, atol=1e-7)


def test_ik_argument_lists_match_movable_joints(arm):
    """Null-space IK lists have one entry per movable joint (PyBullet ignores wrong lengths silently)."""
    movable = [j for j in joint_infos(arm.client, arm.body) if j.movable]
    assert len(movable) == 9
    assert len(arm.lower) == len(arm.upper) == len(arm.ranges) == len(arm.rest) == len(movable)


@pytest.mark.parametrize("target", [(0.45, 0.3, 0.05), (0.3, -0.175, 0.03), (0.65, 0.175, 0.06), (0.2, -0.6, 0.02)])
def test_ik_is_checked_by_fk_and_within_limits(arm, target):
    """IK answers reach the pose (FK error below tolerance) with every joint inside its limits."""
    for yaw in (-1.2, 0.0, 0.7):
        r = arm.ik(target, yaw)
        assert r.ok, (target, yaw, r)
        q = np.array(r.q)
        T = arm.fk(q)
        assert np.linalg.norm(T[:3, 3] - target) == pytest.approx(r.pos_error, abs=1e-12)
        assert r.pos_error < arm.params.ik_tol and rotation_angle(T[:3, :3], down_matrix(yaw)) < arm.params.ik_orn_tol
        assert np.all(q >= arm.lower[:7] - 1e-12) and np.all(q <= arm.upper[:7] + 1e-12)


def test_ik_reports_unreachable(arm):
    """A pose out of reach is reported as not ok, with its error, rather than returned as if solved."""
    r = arm.ik((1.5, 0.0, 0.1), 0.0)
    assert not r.ok and r.pos_error > 0.3


def test_down_matrix_points_down_with_yaw():
    """The tool z axis points down and the closing axis (tool y) lies along (cos yaw, sin yaw)."""
    R = down_matrix(0.4)
    assert np.allclose(R[:, 2], (0, 0, -1))
    assert np.allclose(abs(R[:, 1] @ (math.cos(0.4), math.sin(0.4), 0.0)), 1.0)


def test_arc_path_keeps_radius():
    """An arc between two points at the same radius stays at that radius; a line goes straight."""
    a, b = np.array([0.3, -0.3, 0.1]), np.array([0.3, 0.3, 0.2])
    arc = Path3(a, b, arc=True)
    for s in np.linspace(0, 1, 7):
        p = arc.at(float(s))
        assert math.hypot(p[0], p[1]) == pytest.approx(math.hypot(0.3, 0.3))
    assert np.allclose(arc.at(1.0), b) and np.allclose(Path3(a, b, arc=False).at(0.5), (a + b) / 2)
    assert arc.length() > np.linalg.norm(b - a)


def test_move_line_reaches_with_bounded_steps():
    """A line move ends within the reach tolerance and its step count is bounded by the params."""
    with World() as w:
        w.add_table()
        arm = Arm(w)
        p = arm.params
        for target, yaw in (((0.5, 0.2, 0.1), 0.4), ((0.35, -0.3, 0.05), -0.8)):
            r = arm.move_line(target, yaw, speed=0.6)
            assert r.reached and r.ik_failures == 0
            assert np.linalg.norm(arm.tool_pos() - target) <= p.reach_tol
            assert 0 < r.steps <= p.max_move_steps + p.settle_steps
            assert r.max_deviation < 0.02
            assert abs(((arm.tool_yaw() - yaw + math.pi / 2) % math.pi) - math.pi / 2) < 0.02


def test_move_line_refuses_unreachable_without_moving():
    """A line to an unreachable point reports IK failures and does not move the arm."""
    with World() as w:
        arm = Arm(w)
        before = arm.tool_pos()
        r = arm.move_line((1.6, 0.0, 0.1), 0.0)
        assert not r.reached and r.ik_failures > 0 and r.steps == 0
        assert np.allclose(arm.tool_pos(), before)


def test_fingers_gear_coupled_and_force_limited():
    """Both fingers move together (gear constraint) and their motors never exceed the set force."""
    with World() as w:
        arm = Arm(w, ArmParams(finger_force=15.0))
        for width in (0.05, 0.02, 0.07):
            g = arm.grip(width)
            a, b = (s[0] for s in pb.getJointStates(arm.body, list(arm.fingers), physicsClientId=w.client))
            assert abs(a - b) < 1e-3 and g.gap == pytest.approx(width, abs=2e-3)
            assert g.steps <= arm.params.grip_steps
        arm.grip(0.0)
        for s in pb.getJointStates(arm.body, list(arm.fingers), physicsClientId=w.client):
            assert abs(s[3]) <= 15.0 + 1e-6


def test_finger_friction_set(arm):
    """Fingers get the configured lateral, spinning and rolling friction."""
    for f in arm.fingers:
        d = pb.getDynamicsInfo(arm.body, f, physicsClientId=arm.client)
        assert d[1] == pytest.approx(arm.params.finger_friction)
        assert d[6] == pytest.approx(arm.params.finger_rolling_friction)
        assert d[7] == pytest.approx(arm.params.finger_spinning_friction)


def test_params_reject_bad_values():
    """Invalid tunables are refused naming the field."""
    with pytest.raises(ValueError, match="finger_force"):
        ArmParams(finger_force=0.0)
    with pytest.raises(ValueError, match="max_waypoints"):
        ArmParams(max_waypoints=0)
    with pytest.raises(ValueError, match="speed"), World() as w:
        Arm(w).move_line((0.4, 0.0, 0.2), 0.0, speed=0.0)
