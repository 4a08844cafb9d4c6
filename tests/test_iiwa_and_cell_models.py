"""The authored iiwa 7 R800 and cell models, loaded offline, against reference_numbers.md section 4."""

import math

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph

from hrsf_drake import cell_model, iso15066, model_paths, robot_data
from hrsf_drake.body_regions import ROBOT_LABEL_LIMIT
from hrsf_drake.robots import IIWA7
from hrsf_drake.scene_geometry import body_geometries, instance_geometries

# Reference table 4.2: position limit (deg), max speed (deg/s), max torque (Nm) per axis, iiwa 7.
REFERENCE_LIMITS = [(170, 98, 176), (120, 98, 176), (170, 100, 110), (120, 130, 110),
                    (170, 140, 110), (120, 180, 40), (175, 180, 40)]
# Reference table 4.3: link masses 1-7 (kg), Drake iiwa7 SDF.
REFERENCE_MASSES = [2.7025, 2.7258, 3.175, 2.73, 1.69, 1.8, 0.4]


@pytest.fixture(scope="module")
def iiwa_plant():
    plant = MultibodyPlant(0.001)
    parser = Parser(plant)
    model_paths.configure_parser(parser)
    (iiwa,) = parser.AddModels(url=model_paths.IIWA_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("iiwa_link_0"))
    plant.Finalize()
    return plant, iiwa


def test_models_resolve_offline_without_drake_models():
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    model_paths.configure_parser(parser)
    assert parser.package_map().GetPath(model_paths.PACKAGE_NAME) == str(model_paths.models_dir())
    for url in (model_paths.IIWA_URL, model_paths.CELL_URL):
        text = model_paths.resolve_url(url).read_text()
        assert "package://" not in text and "drake_models" not in text
        assert parser.AddModels(url=url)


def test_forward_kinematics_at_the_zero_pose(iiwa_plant):
    plant, _ = iiwa_plant
    context = plant.CreateDefaultContext()
    p_flange = plant.GetFrameByName("iiwa_flange").CalcPoseInWorld(context).translation()
    # d1 + d3 + d5 + d7 = 0.340 + 0.400 + 0.400 + 0.126 m, straight up.
    assert p_flange[2] == pytest.approx(1.266, abs=0.002)
    assert np.linalg.norm(p_flange[:2]) < 1e-9
    # Joint axes A2, A4, A6 at d1, d1 + d3, d1 + d3 + d5.
    for link, z in (("iiwa_link_2", 0.34), ("iiwa_link_4", 0.74), ("iiwa_link_6", 1.14)):
        assert plant.GetFrameByName(link).CalcPoseInWorld(context).translation()[2] == (
            pytest.approx(z, abs=1e-9))
    p_tcp = plant.GetFrameByName("tcp").CalcPoseInWorld(context).translation()
    assert p_tcp[2] == pytest.approx(1.266 + 0.21, abs=1e-9)


def test_zero_pose_bends_at_a4_like_the_real_arm(iiwa_plant):
    """Rotating A4 by 90 degrees swings the flange horizontally by d5 + d7 about the A4 axis."""
    plant, _ = iiwa_plant
    context = plant.CreateDefaultContext()
    q = np.zeros(7)
    q[3] = math.pi / 2
    plant.SetPositions(context, q)
    p = plant.GetFrameByName("iiwa_flange").CalcPoseInWorld(context).translation()
    assert p[2] == pytest.approx(0.74, abs=1e-6)
    assert np.linalg.norm(p[:2]) == pytest.approx(0.526, abs=1e-6)


def test_joint_limits_match_the_reference_table(iiwa_plant):
    plant, _ = iiwa_plant
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    speed, effort = plant.GetVelocityUpperLimits(), plant.GetEffortUpperLimits()
    for i, (q_deg, v_deg, tau) in enumerate(REFERENCE_LIMITS):
        assert upper[i] == pytest.approx(math.radians(q_deg), abs=1e-4)
        assert lower[i] == pytest.approx(-math.radians(q_deg), abs=1e-4)
        assert speed[i] == pytest.approx(math.radians(v_deg), abs=1e-4)
        assert effort[i] == pytest.approx(tau)
    joints = robot_data.joints(IIWA7)
    assert [j.effort for j in joints] == [t for _, _, t in REFERENCE_LIMITS]


def test_masses_and_the_stated_moving_mass(iiwa_plant):
    plant, iiwa = iiwa_plant
    masses = [plant.GetBodyByName(f"iiwa_link_{i}").default_mass() for i in range(1, 8)]
    assert masses == pytest.approx(REFERENCE_MASSES)
    assert robot_data.moving_mass(IIWA7) == pytest.approx(sum(masses))
    assert robot_data.moving_mass(IIWA7) == pytest.approx(15.2233)
    assert robot_data.payload(IIWA7) == plant.GetBodyByName("tool").default_mass() == 1.0
    robot = iso15066.iiwa_pfl_robot()
    assert robot.effective_mass == pytest.approx(15.2233 / 2 + 1.0)
    # The URDF states the same numbers in its header.
    text = model_paths.resolve_url(model_paths.IIWA_URL).read_text()
    assert "M = 15.2233 kg" in text and "m_L = 1.0 kg" in text and "m_R = M/2 + m_L = 8.612 kg" in text
    for body in (plant.get_body(i) for i in plant.GetBodyIndices(iiwa)):
        inertia = body.default_rotational_inertia()
        assert np.all(np.linalg.eigvalsh(inertia.CopyToFullMatrix3()) > 0), body.name()


def test_cell_frames_and_robot_labels():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    model = cell_model.add_robot_and_cell(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    X_WB = plant.GetFrameByName("iiwa_link_0").CalcPoseInWorld(context)
    assert X_WB.translation() == pytest.approx([0, 0, 0.8])
    for i in (1, 2, 3):
        p = plant.GetFrameByName(f"screw_{i}").CalcPoseInWorld(context).translation()
        assert p[2] == pytest.approx(1.11)
        assert 0.4 < np.linalg.norm(p[:2]) < 0.8  # within the iiwa's 0.8 m reach
    X_WC = plant.GetFrameByName("camera_mount").CalcPoseInWorld(context)
    # The camera looks down into the cell (its z axis, out of the lens, points down and forward).
    z_C = X_WC.rotation().col(2)
    assert z_C[2] < -0.3 and z_C[0] > 0.5
    assert X_WC.rotation().col(1)[2] < 0  # image y points down
    scanner = plant.GetFrameByName("laser_scanner").CalcPoseInWorld(context)
    assert scanner.translation()[2] == pytest.approx(0.30)
    inspector = scene_graph.model_inspector()
    for geometry_id in inspector.GetAllGeometryIds():
        props = inspector.GetPerceptionProperties(geometry_id)
        if props is not None:
            assert int(props.GetProperty("label", "id")) < ROBOT_LABEL_LIMIT
    assert plant.num_positions() == plant.num_positions(model.robot) == 7


def test_robot_self_collisions_are_filtered():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    model = cell_model.add_robot_and_cell(plant)
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    # A folded wrist in which link 7 and the tool overlap link 5.
    plant.SetPositions(plant_context, model.robot, [0, 0.5, 0, -1.5, 0, 2.09, 0])
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    iiwa_bodies = {plant.get_body(i).name() for i in plant.GetBodyIndices(model.robot)}
    for pair in query.ComputePointPairPenetration():
        names = {plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()
                 for g in (pair.id_A, pair.id_B)}
        assert not names <= iiwa_bodies, names


def test_instance_geometries_are_the_instances_geometries_body_by_body():
    model = cell_model.make_robot_model()
    plant, inspector = model.plant, model.scene_graph.model_inspector()
    for instance in (model.model.robot, model.model.cell):
        per_body = body_geometries(plant, inspector, instance, Role.kProximity)
        assert [b for b, _ in per_body] == list(plant.GetBodyIndices(instance))
        ids = instance_geometries(plant, inspector, instance, Role.kProximity)
        assert ids == [g for _, geometry_ids in per_body for g in geometry_ids] and ids
        expected = {g for g in inspector.GetAllGeometryIds(Role.kProximity)
                    if plant.GetBodyFromFrameId(inspector.GetFrameId(g)).model_instance() == instance}
        assert set(ids) == expected and len(ids) == len(expected)
    assert instance_geometries(plant, inspector, model.model.robot, Role.kPerception)
