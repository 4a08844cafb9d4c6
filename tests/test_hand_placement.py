"""The worker who rests a hand on the engine block (hand_placement, adversary action rest_hand)
and the cell surfaces a physical worker's hands touch (physical_mannequin hand_supports)."""

import math

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from conftest import ROOT
from hrsf_drake import mannequin, physical_mannequin
from hrsf_drake.adversary import AdversaryConfig
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.diagrams.robot_station import add_robot_plant
from hrsf_drake.hand_placement import (
    HAND, HAND_BACK, HAND_CENTRE, ORIENTATION_TOLERANCE, POSITION_TOLERANCE, HandPlacementError,
    rest_hand_posture)
from hrsf_drake.scenario import HumanConfig, RobotConfig, load_scenario
from hrsf_drake.scene_geometry import instance_geometries

POINT = (0.55, -0.15, 1.12)  # the contact_clamp scenario's: on the block, over screw 1


def _base(x, y):
    return (x, y, math.atan2(-y, 0.35 - x))  # facing the middle of the table, as the worker does


def test_the_hand_rests_on_the_point_back_up():
    posture = rest_hand_posture(_base(1.2, -0.4), POINT)
    plant = MultibodyPlant(0.0)
    instance = mannequin.add_mannequin(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    q = mannequin.pose_vector(plant, instance, base_x=1.2, base_y=-0.4,
                              base_yaw=_base(1.2, -0.4)[2], **posture)
    plant.SetPositions(context, instance, q)
    X_WH = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(HAND, instance))
    assert np.allclose(X_WH.multiply(HAND_CENTRE), POINT, atol=POSITION_TOLERANCE * 1.01)
    back = X_WH.rotation().multiply(HAND_BACK)
    assert math.acos(np.clip(back[2], -1, 1)) <= ORIENTATION_TOLERANCE + 1e-6


def test_a_point_out_of_reach_is_refused_with_the_point():
    with pytest.raises(HandPlacementError, match=r"\[0.55, -0.15, 1.12\].*out of the arm's reach"):
        rest_hand_posture(_base(2.5, -0.4), POINT)


def test_rest_hand_needs_its_point_and_only_it_has_one():
    with pytest.raises(ConfigError, match="hand_point"):
        AdversaryConfig(action="rest_hand").validate()
    with pytest.raises(ConfigError, match="hand_point"):
        AdversaryConfig(action="reach", hand_point=[0.5, 0.0, 1.1]).validate()
    AdversaryConfig(action="rest_hand", hand_point=list(POINT)).validate()


def test_hand_supports_need_a_physical_worker():
    with pytest.raises(ConfigError, match="physical_hand_supports"):
        HumanConfig(physical_hand_supports=["engine_block"]).validate()
    scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="contact_clamp")
    assert scenario.human.physical_hand_supports == ["engine_block"]


def _physical(hand_supports):
    builder = DiagramBuilder()
    robot = add_robot_plant(builder, RobotConfig(time_step=1e-3))
    human = physical_mannequin.add_physical_mannequin(
        robot.plant, robot.scene_graph, robot_instance=robot.model.robot,
        cell_instance=robot.model.cell, resolution_hint=0.02, hand_supports=hand_supports)
    robot.plant.Finalize()
    return robot, human


def test_only_the_hands_touch_the_named_cell_bodies():
    robot, human = _physical(["engine_block"])
    plant, inspector = robot.plant, robot.scene_graph.model_inspector()

    def ids(body_name, instance):
        frame = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(body_name, instance).index())
        return inspector.GetGeometries(frame, Role.kProximity)

    block = ids("engine_block", robot.model.cell)
    others = [g for g in instance_geometries(plant, inspector, robot.model.cell, Role.kProximity)
              if g not in block]
    assert block and others
    for hand in physical_mannequin.HANDS:
        for h in ids(hand, human.instance):
            assert not any(inspector.CollisionFiltered(h, b) for b in block)
            assert all(inspector.CollisionFiltered(h, c) for c in others)
    for torso in ids("torso", human.instance):
        assert all(inspector.CollisionFiltered(torso, b) for b in block)
    # The support is rigid hydroelastic (a pressure field against the compliant hand).
    assert inspector.GetProximityProperties(block[0]).HasProperty("hydroelastic",
                                                                  "compliance_type")


def test_an_unknown_hand_support_is_named():
    with pytest.raises(ValueError, match=r"hand_supports: no cell body named \['workbench'\]"):
        _physical(["workbench"])
