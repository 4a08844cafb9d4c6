"""A posture that rests the worker's hand on a surface: inverse kinematics of the mannequin's arm.

The adversarial worker `rest_hand` (`adversary_scripts`) lays the back of its right hand up, palm
down, on a point of the cell (the engine block's top at a screw), where the robot's tool comes
down: the clamp of ISO/TS 15066's quasi-static contact, a hand pinned between the tool and the
workpiece. With the worker's base (x, y, yaw) where it stands, `rest_hand_posture` finds the
torso and right-arm joints (`FREE_JOINTS`, within the URDF's limits; every other joint at 0) that
put the hand's centre at the point with the back of the hand facing up (the hand's thin axis
vertical within `ORIENTATION_TOLERANCE`), closest to a natural lean and reach (`NOMINAL`). A
worker of another stature is solved on its own scaled mannequin (`mannequin_scaling`).

Drake model code (MultibodyPlant, InverseKinematics); no Diagram.
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve

from hrsf_drake import mannequin
from hrsf_drake.mannequin_scaling import REFERENCE_STATURE, stature_scale

HAND = "hand_right"
# The hand's centre in its body frame (m; at 1.75 m, in proportion for another stature): the
# middle of its ellipsoid (models/mannequin), and
# the back of a right hand hanging beside the thigh, palm in: -y of the hand's frame.
HAND_CENTRE = np.array([0.0, 0.0, -0.095])
HAND_BACK = np.array([0.0, -1.0, 0.0])
FREE_JOINTS = ("lumbar_pitch", "lumbar_yaw", "shoulder_right_flexion",
               "shoulder_right_abduction", "shoulder_right_rotation", "elbow_right",
               "wrist_right")
# A lean over the block with the arm forward: the joints the solver stays close to (rad).
NOMINAL = {"lumbar_pitch": 0.3, "shoulder_right_flexion": 1.0, "elbow_right": 0.3}
# A person leans into a reach, never back from it, and does not twist the torso far (rad).
LEAN = {"lumbar_pitch": (0.0, 0.8), "lumbar_yaw": (-0.6, 0.6)}
POSITION_TOLERANCE = 0.002  # m
ORIENTATION_TOLERANCE = 0.6  # rad
STARTS = 8  # solver starts before a point counts as out of reach


class HandPlacementError(ValueError):
    pass


@functools.cache
def _plant(stature: float) -> tuple[MultibodyPlant, object]:
    plant = MultibodyPlant(0.0)
    instance = mannequin.add_mannequin(plant, stature=stature)
    plant.Finalize()
    return plant, instance


@functools.cache
def rest_hand_posture(base: tuple[float, float, float], point: tuple[float, float, float],
                      stature: float = REFERENCE_STATURE) -> dict[str, float]:
    """The joints of `FREE_JOINTS` (name -> rad) that rest the right hand's centre on `point`
    (world, m), back up, with the base of a worker of `stature` (m) at `base` (x, y, yaw);
    HandPlacementError if the point is out of the arm's reach from there."""
    plant, instance = _plant(stature)
    ik = InverseKinematics(plant)
    q = ik.q()
    fixed = {"base_x": base[0], "base_y": base[1], "base_yaw": base[2]}
    nominal = np.zeros(plant.num_positions())
    for name in mannequin.joint_names():
        start = plant.GetJointByName(name, instance).position_start()
        if name in FREE_JOINTS:
            nominal[start] = NOMINAL.get(name, 0.0)
            if name in LEAN:
                ik.prog().AddBoundingBoxConstraint(*LEAN[name], q[start])
        else:
            value = fixed.get(name, 0.0)
            ik.prog().AddBoundingBoxConstraint(value, value, q[start])
            nominal[start] = value
    hand = plant.GetBodyByName(HAND, instance).body_frame()
    p = np.asarray(point, dtype=float)
    ik.AddPositionConstraint(hand, HAND_CENTRE * stature_scale(stature), plant.world_frame(),
                             p - POSITION_TOLERANCE, p + POSITION_TOLERANCE)
    ik.AddAngleBetweenVectorsConstraint(hand, HAND_BACK, plant.world_frame(),
                                        np.array([0.0, 0.0, 1.0]), 0.0, ORIENTATION_TOLERANCE)
    ik.prog().AddQuadraticErrorCost(np.eye(len(q)), nominal, q)
    # Local solver: a few starts, from the nominal lean outward (seeded: the same posture each time).
    rng = np.random.default_rng(0)
    free = [plant.GetJointByName(name, instance).position_start() for name in FREE_JOINTS]
    for attempt in range(STARTS):
        guess = nominal.copy()
        if attempt:
            guess[free] += rng.uniform(-0.8, 0.8, len(free))
        result = Solve(ik.prog(), guess)
        if result.is_success():
            break
    if not result.is_success():
        raise HandPlacementError(
            f"the right hand cannot rest on {list(point)} from a worker standing at "
            f"{list(base[:2])} (yaw {base[2]:.2f} rad): out of the arm's reach")
    solution = result.GetSolution(q)
    return {name: float(solution[plant.GetJointByName(name, instance).position_start()])
            for name in FREE_JOINTS}
