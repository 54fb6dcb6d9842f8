"""The cell's rig: where the overhead and the presentation cameras hang, and where the arm waits while the
overhead camera looks. Shared by every scene (the same table, arm and cameras)."""

from __future__ import annotations

import math

from arrange.camera import CameraSpec

# The workspace the overhead camera must cover (metres): the table region x 0.1..0.8, y -0.8..0.8,
# extended to x = -0.03 because packing objects scatter down to x = 0 beside the arm base.
WORKSPACE_X = (-0.03, 0.80)
WORKSPACE_Y = (-0.80, 0.80)


def overhead_camera(width: int = 1024, height: int = 544, z: float = 1.25, margin: float = 0.02) -> CameraSpec:
    """Camera straight above the workspace centre: image up = +x (away from the arm), image right = -y.

    The vertical field of view is chosen so that the whole workspace (plus `margin`) fits at table height.
    """
    cx = 0.5 * (WORKSPACE_X[0] + WORKSPACE_X[1])
    cy = 0.5 * (WORKSPACE_Y[0] + WORKSPACE_Y[1])
    half_x = 0.5 * (WORKSPACE_X[1] - WORKSPACE_X[0]) + margin  # along image rows (vertical)
    half_y = 0.5 * (WORKSPACE_Y[1] - WORKSPACE_Y[0]) + margin  # along image columns (horizontal)
    fov_v = 2.0 * math.degrees(math.atan(half_x / z))
    fov_from_h = 2.0 * math.degrees(math.atan(half_y / z * height / width))
    return CameraSpec(
        width=width, height=height, fov_deg=max(fov_v, fov_from_h), near=0.5, far=z + 0.5,
        eye=(cx, cy, z), target=(cx, cy, 0.0), up=(1.0, 0.0, 0.0),
    )


def presentation_camera(width: int = 960, height: int = 540) -> CameraSpec:
    """Angled camera behind and above the arm, for frames that people look at (not used by perception)."""
    return CameraSpec(
        width=width, height=height, fov_deg=50.0, near=0.1, far=4.0,
        eye=(-0.55, -0.85, 0.95), target=(0.45, 0.0, 0.0), up=(0.0, 0.0, 1.0),
    )


# Where the arm waits while the overhead camera looks: turned 149 degrees to the back left of its base
# (joint 1 stops at +-166 degrees), so that it hides nothing but the table behind its own base. It goes
# there from the rest point in front along an arc over +y and comes back the same way, always at 0.3 m.
PARK_BEARING, PARK_RADIUS = 2.6, 0.30
PARK_POS = (PARK_RADIUS * math.cos(PARK_BEARING), PARK_RADIUS * math.sin(PARK_BEARING), 0.35)
VIA_POS = (0.25, 0.0, 0.30)

# Objects are scattered from 0.28 m of the base: nearer, the Panda pointing down reaches them only in
# contorted postures (see benchmarks/pick_place.py).
MIN_REACH = 0.28

# The arm's fixed time per pick-and-place (approach, grip, lift, lower, release, retreat) expressed as metres of
# travel at its speed: what a move costs beyond its legs (fitted over demo runs by benchmarks/pick_cost.py:
# 1.66 s per move at 0.72 m/s).
PICK_COST = 1.2
SECONDS_PER_M = 1.387  # and the time per metre of that fit

# On a board (chess from a position) moves are short and take longer than that fit says, 2.27 s each nearly
# whatever the legs (fitted by benchmarks/pick_cost.py --board over chess reset and set-up runs,
# pick_cost_board.md).
BOARD_PICK_COST = 2.0  # 2.27 s per move at 0.90 m/s
BOARD_SECONDS_PER_M = 1.115

# In a tray re-sort (objects picked out of compartments, put into others) legs are shorter than a scatter's and
# the fixed time weighs more (fitted by benchmarks/pick_cost.py --tray over pack --resort 3 runs,
# pick_cost_tray.md); the tray's plans from where objects stand use it.
TRAY_PICK_COST = 1.5  # 1.66 s per move at 0.89 m/s
TRAY_SECONDS_PER_M = 1.126
