"""The worker's body height (`human.stature`): the mannequin scaled uniformly, wherever it is."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Ellipsoid, Role
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from hrsf_drake import mannequin, model_paths
from hrsf_drake.adversary_scripts import arm_length, thrust_time
from hrsf_drake.camera_config import CameraConfig
from hrsf_drake.cell_model import standalone_plant
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.render_scene import RenderScene
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.hand_placement import HAND, HAND_CENTRE, rest_hand_posture
from hrsf_drake.human_motion import STRIDE, make_human_script, stride
from hrsf_drake.keypoint_radius import keypoint_radii
from hrsf_drake.perception import ground_truth
from hrsf_drake.mannequin_scaling import (
    BODY_PRISMATIC_JOINTS, REFERENCE_STATURE, scale_urdf, scaled_mannequin_urdf, stature_scale)
from hrsf_drake.scenario import HumanConfig, load_scenario
from hrsf_drake.scene_geometry import instance_geometries

SCENARIOS = Path(__file__).resolve().parents[1] / "sims" / "scenarios.yaml"
REFERENCE_MASS = 75.011  # kg, the committed URDF with its joint-chain bodies


def _model(stature):
    return mannequin.make_mannequin_model(stature=stature)


def _top_of_head(model, q=None) -> float:
    """The highest point of the standing mannequin's ellipsoids (the skull's vertex), m."""
    plant, inspector = model.plant, model.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    if q is not None:
        plant.SetPositions(context, model.instance, q)
    top = -np.inf
    for g in instance_geometries(plant, inspector, model.instance, Role.kProximity):
        shape = inspector.GetShape(g)
        if isinstance(shape, Ellipsoid):
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
            p = plant.EvalBodyPoseInWorld(context, body).multiply(
                inspector.GetPoseInFrame(g)).translation()
            top = max(top, p[2] + shape.c())
    return top


def _keypoint(model, name, q=None) -> np.ndarray:
    context = model.plant.CreateDefaultContext()
    if q is not None:
        model.plant.SetPositions(context, model.instance, q)
    return model.plant.GetFrameByName(f"kp_{name}", model.instance).CalcPoseInWorld(
        context).translation()


def _lowest_sole(model, q) -> float:
    """The lowest corner of the foot boxes (m) in configuration `q`."""
    plant, inspector = model.plant, model.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, model.instance, q)
    low = np.inf
    for g in instance_geometries(plant, inspector, model.instance, Role.kProximity):
        if not inspector.GetName(g).endswith(("foot_left", "foot_right")):
            continue
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
        X_WG = plant.EvalBodyPoseInWorld(context, body).multiply(inspector.GetPoseInFrame(g))
        size = inspector.GetShape(g)
        half = np.array([size.depth(), size.width(), size.height()]) / 2
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        low = min(low, float(X_WG.multiply((corners * half).T)[2].min()))
    return low


@pytest.mark.parametrize("stature", [1.50, 1.95])
def test_the_scaled_mannequin_stands_as_tall_as_its_stature(stature):
    assert _top_of_head(_model(stature)) == pytest.approx(stature, abs=0.003)


def test_the_reference_mannequin_is_1_75_m():
    assert _top_of_head(_model(REFERENCE_STATURE)) == pytest.approx(1.75, abs=0.003)


def test_segment_lengths_and_breadths_scale_with_stature():
    reference, short = _model(1.75), _model(1.50)
    s = 1.50 / 1.75
    for a, b in (("shoulder_left", "elbow_left"), ("elbow_left", "wrist_left"),
                 ("hip_right", "knee_right"), ("knee_right", "ankle_right"),
                 ("shoulder_left", "shoulder_right"), ("neck", "pelvis_center")):
        length = np.linalg.norm(_keypoint(reference, a) - _keypoint(reference, b))
        scaled = np.linalg.norm(_keypoint(short, a) - _keypoint(short, b))
        assert length > 0.1
        assert scaled == pytest.approx(s * length, rel=1e-6), (a, b)


def test_mass_scales_with_the_cube_and_inertia_with_the_fifth_power():
    s = 1.95 / 1.75
    reference, tall = _model(1.75), _model(1.95)

    def inertias(model):
        plant = model.plant
        return {plant.get_body(b).name(): plant.get_body(b).default_spatial_inertia()
                for b in plant.GetBodyIndices(model.instance)}

    ref, big = inertias(reference), inertias(tall)
    assert sum(m.get_mass() for m in ref.values()) == pytest.approx(REFERENCE_MASS, abs=1e-3)
    assert sum(m.get_mass() for m in big.values()) == pytest.approx(REFERENCE_MASS * s**3,
                                                                    rel=1e-6)
    for name in ("torso", "thigh_left", "head", "hand_right"):
        assert big[name].get_mass() == pytest.approx(ref[name].get_mass() * s**3, rel=1e-6)
        I_ref = ref[name].CalcRotationalInertia().CopyToFullMatrix3()
        I_big = big[name].CalcRotationalInertia().CopyToFullMatrix3()
        np.testing.assert_allclose(I_big, I_ref * s**5, rtol=1e-6, atol=1e-12)
        np.testing.assert_allclose(big[name].get_com(), ref[name].get_com() * s, atol=1e-9)


def _geometry_table(plant, inspector, instance):
    """(name, role, shape type, shape parameters, pose in the body) of every geometry, sorted."""
    rows = []
    for role in (Role.kProximity, Role.kIllustration, Role.kPerception):
        for g in instance_geometries(plant, inspector, instance, role):
            shape = inspector.GetShape(g)
            params = tuple(round(v, 12) for v in _shape_params(shape))
            X = inspector.GetPoseInFrame(g).GetAsMatrix4()
            rows.append((inspector.GetName(g), int(role), type(shape).__name__, params,
                         tuple(np.round(X.ravel(), 12))))
    return sorted(rows)


def _shape_params(shape):
    for names in (("width", "depth", "height"), ("a", "b", "c"), ("radius", "length"),
                  ("radius",)):
        if all(hasattr(shape, n) for n in names):
            return [getattr(shape, n)() for n in names]
    raise AssertionError(f"unknown shape {shape}")


def _plant_from(load):
    plant, scene_graph = standalone_plant()
    parser = Parser(plant, scene_graph)
    model_paths.configure_parser(parser)
    (instance,) = load(parser)
    plant.Finalize()
    return plant, scene_graph, instance


def _joint_table(plant, instance):
    rows = []
    for j in plant.GetJointIndices(instance):
        joint = plant.get_joint(j)
        rows.append((joint.name(), joint.type_name(),
                     tuple(joint.frame_on_parent().GetFixedPoseInBodyFrame().translation()),
                     tuple(joint.position_lower_limits()), tuple(joint.position_upper_limits())))
    return rows


def test_the_default_mannequin_is_the_committed_urdf():
    reference_text = model_paths.resolve_url(model_paths.MANNEQUIN_URL).read_text()
    assert scaled_mannequin_urdf(REFERENCE_STATURE) == reference_text
    assert stature_scale(REFERENCE_STATURE) == 1.0
    # The scaler itself at s = 1 drops and changes nothing that Drake reads.
    committed = _plant_from(lambda p: p.AddModels(url=model_paths.MANNEQUIN_URL))
    rescaled = _plant_from(lambda p: p.AddModelsFromString(scale_urdf(reference_text, 1.0),
                                                           "urdf"))
    (plant, scene_graph, instance), (plant2, scene_graph2, instance2) = committed, rescaled
    assert (_geometry_table(plant, scene_graph.model_inspector(), instance)
            == _geometry_table(plant2, scene_graph2.model_inspector(), instance2))
    assert _joint_table(plant, instance) == _joint_table(plant2, instance2)
    assert plant.num_frames() == plant2.num_frames()
    # add_mannequin's default is the committed model, geometry for geometry.
    default = _model(REFERENCE_STATURE)
    plant, scene_graph, instance = committed
    assert (_geometry_table(default.plant, default.scene_graph.model_inspector(), default.instance)
            == _geometry_table(plant, scene_graph.model_inspector(), instance))


def test_a_scaled_mannequin_keeps_its_self_collision_filter_and_labels():
    model = _model(1.60)
    inspector = model.scene_graph.model_inspector()
    assert not inspector.GetCollisionCandidates()  # every mannequin body ignores every other
    regions = mannequin.region_geometries(model.plant, inspector, model.instance, Role.kPerception)
    assert len(regions) == len(instance_geometries(model.plant, inspector, model.instance,
                                                   Role.kPerception)) > 20


def test_only_the_pelvis_height_travel_scales():
    plant = _model(1.95).plant
    reference = _model(1.75).plant
    prismatic = {plant.get_joint(j).name() for j in plant.GetJointIndices()
                 if plant.get_joint(j).type_name() == "prismatic"}
    assert prismatic == {"base_x", "base_y", *BODY_PRISMATIC_JOINTS}
    s = 1.95 / 1.75
    for name in prismatic:
        factor = s if name in BODY_PRISMATIC_JOINTS else 1.0
        np.testing.assert_allclose(plant.GetJointByName(name).position_lower_limits(),
                                   reference.GetJointByName(name).position_lower_limits() * factor)


@pytest.mark.parametrize("stature", [1.50, 1.75, 1.95])
def test_a_scaled_worker_sits_with_its_soles_on_the_floor(stature):
    model = _model(stature)
    q = mannequin.sitting_pose(model.plant, model.instance, stature)
    assert _lowest_sole(model, q) == pytest.approx(0.0, abs=1e-6)
    # A 1.50 m worker sits lower than a 1.75 m one.
    if stature < REFERENCE_STATURE:
        assert _top_of_head(model, q) < _top_of_head(_model(1.75), mannequin.sitting_pose(
            _model(1.75).plant, _model(1.75).instance))


@pytest.mark.parametrize("text, value", [("1.49", 1.49), ("1.96", 1.96), (".nan", math.nan)])
def test_a_stature_out_of_range_is_rejected_naming_the_field(text, value):
    with pytest.raises(ConfigError, match=r"human\.stature: must be in \[1\.5, 1\.95\] m"):
        load_scenario(scenario_text=f"{{human: {{stature: {text}}}}}")
    with pytest.raises(ValueError, match="stature"):
        mannequin.make_mannequin_model(stature=value)


@pytest.mark.parametrize("value", [1.50, 1.95])
def test_the_range_is_inclusive(value):
    assert load_scenario(scenario_text=f"{{human: {{stature: {value}}}}}").human.stature == value


def test_body_lengths_of_the_motion_scale_with_stature():
    assert stride(1.75) == STRIDE and stride(1.50) == pytest.approx(STRIDE * 1.50 / 1.75)
    assert arm_length(1.95) == pytest.approx(0.75 * 1.95 / 1.75)
    assert thrust_time(2.0, 1.50) < thrust_time(2.0)
    # The sitting worker's pelvis goes down in proportion; the joint angles are the same.
    scripts = {h: make_human_script(HumanConfig(stature=h, sitting_probability=1.0), 1,
                                    duration=30.0) for h in (1.50, 1.75)}
    pelvis = {h: s.joint("pelvis_height").min() for h, s in scripts.items()}
    assert pelvis[1.75] == pytest.approx(mannequin.SITTING["pelvis_height"])
    assert pelvis[1.50] == pytest.approx(pelvis[1.75] * 1.50 / 1.75)
    np.testing.assert_array_equal(scripts[1.50].joint("hip_left_flexion").max(),
                                  scripts[1.75].joint("hip_left_flexion").max())


def test_the_hand_rests_on_the_point_for_a_short_worker():
    # The contact_clamp scenario's point on the block, over screw 1 (tests/test_hand_placement.py).
    base, point = (1.2, -0.4, math.atan2(0.4, 0.35 - 1.2)), (0.55, -0.15, 1.12)
    posture = rest_hand_posture(base, point, 1.55)
    model = _model(1.55)
    plant = model.plant
    q = mannequin.pose_vector(plant, model.instance, base_x=base[0], base_y=base[1],
                              base_yaw=base[2], **posture)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, model.instance, q)
    p = plant.GetBodyByName(HAND, model.instance).body_frame().CalcPoseInWorld(context).multiply(
        HAND_CENTRE * stature_scale(1.55))
    np.testing.assert_allclose(p, point, atol=0.003)
    assert posture != rest_hand_posture(base, point)  # a shorter arm needs another posture


def test_keypoint_radii_grow_with_the_body():
    small, reference = keypoint_radii(_model(1.50)), keypoint_radii(_model(1.75))
    assert small.keys() == reference.keys()
    for region, r in reference.items():
        assert small[region] == pytest.approx(r * 1.50 / 1.75, rel=0.05, abs=0.006), region


def _episode(name: str, method: str, stature: float):
    scenario = load_scenario(filename=SCENARIOS, scenario_name=name, scenario_text=(
        f"{{human: {{stature: {stature}}}, simulation: {{max_time: 2.0}}}}"))
    setup = prepare_study(scenario)
    parts = build_hrsf_screwing_diagram(setup, parse_method(method), 0)
    return setup, parts, simulate_screwing(setup, parse_method(method), 0, parts=parts)


def _oracle_head(setup, parts) -> float:
    """The oracle perception's true head keypoint height (m) at the start of a run."""
    context = parts.new_context(0, setup.path.home)
    oracle = parts.systems["perception"]
    points, regions = oracle.true_points(oracle.GetMyContextFromRoot(context))
    return float(points[0][2])


def test_a_short_kinematic_worker_runs_and_the_oracle_sees_a_lower_head():
    heads = {}
    for stature in (1.55, 1.95):
        setup, parts, run = _episode("quick", "oracle_pose_estimation", stature)
        assert run.simulated_time == pytest.approx(2.0)
        assert run.judge is not None
        heads[stature] = _oracle_head(setup, parts)
        # The worker that the cameras render and the judge measures is the same scaled body.
        plant = parts.human_plant
        instance = plant.GetModelInstanceByName(mannequin.MODEL_NAME)
        z = plant.GetFrameByName("kp_head", instance).CalcPoseInWorld(
            plant.CreateDefaultContext()).translation()[2]
        assert z == pytest.approx(1.635 * stature / 1.75)
    # kp_head is the skull's centre: 1.635 m x stature / 1.75 standing.
    assert heads[1.55] == pytest.approx(1.635 * 1.55 / 1.75, abs=1e-6)
    assert heads[1.55] < heads[1.95] - 0.3


def test_a_short_physical_worker_runs():
    setup, parts, run = _episode("contact", "safety_off", 1.55)
    assert parts.physical is not None
    assert run.simulated_time == pytest.approx(2.0)
    plant = parts.robot.plant
    head = plant.GetFrameByName("kp_head", parts.physical.instance)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, parts.physical.instance,
                       np.zeros(plant.num_positions(parts.physical.instance)))
    assert head.CalcPoseInWorld(context).translation()[2] == pytest.approx(1.635 * 1.55 / 1.75)
    total = sum(plant.get_body(b).default_mass()
                for b in plant.GetBodyIndices(parts.physical.instance))
    assert total == pytest.approx(REFERENCE_MASS * (1.55 / 1.75) ** 3, rel=1e-6)


def test_a_mannequin_of_another_stature_is_not_the_default():
    plant = MultibodyPlant(0.0)
    a = mannequin.add_mannequin(plant, model_name="short", stature=1.5)
    b = mannequin.add_mannequin(plant, model_name="default")
    plant.Finalize()
    z = [plant.GetFrameByName("kp_head", i).CalcPoseInWorld(plant.CreateDefaultContext())
         .translation()[2] for i in (a, b)]
    assert z[0] == pytest.approx(z[1] * 1.5 / 1.75)


def test_the_render_scene_renders_the_scaled_worker():
    heads, pixels = {}, {}
    for stature in (1.50, 1.75):
        scene = RenderScene(CameraConfig(), stature=stature)
        q = mannequin.pose_vector(scene.plant, scene.worker, base_x=2.0, base_yaw=np.pi)
        scene.plant.SetPositions(scene.plant_context, scene.worker, q)
        p_W = ground_truth.keypoints_in_world(scene.plant, scene.plant_context, scene.worker)
        heads[stature] = p_W[0, 2]
        _, _, label = scene.render_images()
        pixels[stature] = int((ground_truth.region_index_image(label) > 0).sum())
    assert heads[1.50] == pytest.approx(heads[1.75] * 1.50 / 1.75)
    assert 0 < pixels[1.50] < pixels[1.75]  # the camera sees the smaller body
