"""Tests of the worker mannequin model (models/mannequin) and its helper hrsf_drake.mannequin."""

from __future__ import annotations

import importlib.util
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
    RenderLabel,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import CalcSpatialInertia, SpatialInertia
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo

from hrsf_drake import mannequin, model_paths
from hrsf_drake.body_regions import (
    KEYPOINTS,
    MANNEQUIN_PARTS,
    ROBOT_LABEL_LIMIT,
    BodyRegion,
    keypoint_frame_name,
    region_of_label,
)
from hrsf_drake.scene_geometry import instance_geometries

GENERATOR = Path(__file__).resolve().parents[1] / "models" / "mannequin" / "make_mannequin.py"
RENDERER = "vtk"


def _load_generator():
    spec = importlib.util.spec_from_file_location("make_mannequin", GENERATOR)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class Scene:
    """A plant with the mannequin, its SceneGraph (with a VTK renderer) and a diagram context."""

    def __init__(self):
        builder = DiagramBuilder()
        self.plant, self.scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        self.instance = mannequin.add_mannequin(self.plant)
        self.plant.Finalize()
        self.scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)
        self.sg_context = self.scene_graph.GetMyContextFromRoot(self.context)
        self.inspector = self.scene_graph.model_inspector()

    def pose(self, **joints):
        q = mannequin.pose_vector(self.plant, self.instance, **joints)
        self.plant.SetPositions(self.plant_context, self.instance, q)
        return self.scene_graph.get_query_output_port().Eval(self.sg_context)

    def p_W(self, keypoint):
        frame = self.plant.GetFrameByName(keypoint_frame_name(keypoint), self.instance)
        return frame.CalcPoseInWorld(self.plant_context).translation()

    def R_W(self, body_name):
        body = self.plant.GetBodyByName(body_name, self.instance)
        return body.EvalPoseInWorld(self.plant_context).rotation().matrix()

    def geometries(self, role):
        """Part name -> list of GeometryIds with `role`, over the mannequin's bodies."""
        result = {}
        for geometry_id in instance_geometries(self.plant, self.inspector, self.instance, role):
            part = self.inspector.GetName(geometry_id).rsplit("::", 1)[-1]
            result.setdefault(part, []).append(geometry_id)
        return result

    def z_range(self, query, geometry_id):
        """(lowest, highest) world z of a geometry, from its oriented bounding box (exact for
        boxes; exact for the other primitives when their axes are world-aligned or horizontal)."""
        obb = query.ComputeObbInWorld(geometry_id)
        R = obb.pose().rotation().matrix()
        extent = float(np.abs(R[2, :]) @ obb.half_width())
        z = obb.pose().translation()[2]
        return z - extent, z + extent


@pytest.fixture(scope="module")
def scene():
    return Scene()


def test_urdf_is_the_generator_output():
    generator = _load_generator()
    committed = model_paths.resolve_url(model_paths.MANNEQUIN_URL).read_text()
    assert committed == generator.make_urdf(), "run models/mannequin/make_mannequin.py"


def test_every_part_once_per_role_and_nothing_else(scene):
    all_ids = set()
    for role in (Role.kIllustration, Role.kPerception, Role.kProximity):
        by_part = scene.geometries(role)
        assert sorted(by_part) == sorted(MANNEQUIN_PARTS), role
        assert all(len(ids) == 1 for ids in by_part.values()), role
        all_ids |= {ids[0] for ids in by_part.values()}
    # Visual geometries carry illustration and perception; collision geometries proximity only.
    assert len(all_ids) == 2 * len(MANNEQUIN_PARTS)
    # No geometry anywhere in the scene besides the mannequin's.
    assert set(scene.inspector.GetAllGeometryIds()) == all_ids


def test_every_region_is_covered(scene):
    regions = mannequin.region_geometries(scene.plant, scene.inspector, scene.instance)
    assert set(regions.values()) == set(BodyRegion)
    assert len(regions) == len(MANNEQUIN_PARTS)
    for geometry_id, region in regions.items():
        assert MANNEQUIN_PARTS[scene.inspector.GetName(geometry_id).split("::")[-1]] is region


def test_perception_labels_are_region_labels(scene):
    for part, (geometry_id,) in scene.geometries(Role.kPerception).items():
        properties = scene.inspector.GetPerceptionProperties(geometry_id)
        label = properties.GetProperty("label", "id")
        assert label == RenderLabel(MANNEQUIN_PARTS[part].label), part
        assert int(label) > ROBOT_LABEL_LIMIT
        assert region_of_label(int(label)) is MANNEQUIN_PARTS[part]
        # The colour survives the relabelling.
        assert properties.HasProperty("phong", "diffuse"), part
        illustration = scene.inspector.GetIllustrationProperties(geometry_id)
        np.testing.assert_array_equal(properties.GetProperty("phong", "diffuse").rgba,
                                      illustration.GetProperty("phong", "diffuse").rgba,
                                      err_msg=part)


def test_total_mass(scene):
    mass = scene.plant.CalcTotalMass(scene.plant_context, [scene.instance])
    assert mass == pytest.approx(75.0, rel=0.01)


def test_link_inertias_are_those_of_the_solid_parts(scene):
    """Each body's spatial inertia equals the sum of Drake's solid-shape inertias of its parts, with
    the generator's part masses; every body's inertia is physically valid."""
    generator = _load_generator()
    masses = generator.part_masses(generator._build_parts())
    parts_of_body = {}
    for part, (geometry_id,) in scene.geometries(Role.kProximity).items():
        parts_of_body.setdefault(scene.inspector.GetFrameId(geometry_id), []).append(
            (part, geometry_id))
    for body_index in scene.plant.GetBodyIndices(scene.instance):
        body = scene.plant.get_body(body_index)
        M_BBo_B = body.default_spatial_inertia()
        assert M_BBo_B.IsPhysicallyValid(), body.name()
        assert np.all(np.linalg.eigvalsh(M_BBo_B.CalcRotationalInertia().CopyToFullMatrix3())
                      > 0), body.name()
        members = parts_of_body.get(scene.plant.GetBodyFrameIdOrThrow(body_index), [])
        if not members:
            assert body.default_mass() == pytest.approx(1e-3)
            continue
        expected = SpatialInertia.Zero()
        for part, geometry_id in members:
            shape = scene.inspector.GetShape(geometry_id)
            volume = CalcSpatialInertia(shape, 1.0).get_mass()
            M_GGo_G = CalcSpatialInertia(shape, masses[part] / volume)
            X_BG = scene.inspector.GetPoseInFrame(geometry_id)
            expected += M_GGo_G.ReExpress(X_BG.rotation()).Shift(-X_BG.translation())
        np.testing.assert_allclose(M_BBo_B.CopyToFullMatrix6(), expected.CopyToFullMatrix6(),
                                   rtol=1e-6, atol=1e-8, err_msg=body.name())


def test_segment_masses_follow_de_leva():
    generator = _load_generator()
    masses = generator.part_masses(generator._build_parts())
    assert masses["thigh_left"] == pytest.approx(0.1416 * 75)
    assert masses["hand_right"] == pytest.approx(0.0061 * 75)
    assert masses["lower_leg_left"] + masses["foot_left"] == pytest.approx((0.0433 + 0.0137) * 75)
    assert masses["skull"] + masses["face"] + masses["neck"] == pytest.approx(0.0694 * 75)
    trunk = ("chest", "upper_back", "abdomen", "lower_back", "pelvis", "shoulder_left",
             "shoulder_right")
    assert sum(masses[p] for p in trunk) == pytest.approx(0.4346 * 75)
    assert sum(masses.values()) == pytest.approx(75.0)


def test_standing_stature_and_soles(scene):
    query = scene.pose()
    ranges = {part: scene.z_range(query, ids[0])
              for part, ids in scene.geometries(Role.kProximity).items()}
    assert ranges["skull"][1] == pytest.approx(1.75, abs=0.02)
    assert max(hi for _, hi in ranges.values()) == ranges["skull"][1]
    for foot in ("foot_left", "foot_right"):
        assert ranges[foot][0] == pytest.approx(0.0, abs=1e-9)
    assert min(lo for lo, _ in ranges.values()) == pytest.approx(0.0, abs=1e-9)


def test_sitting_pose(scene):
    q = mannequin.sitting_pose(scene.plant, scene.instance)
    assert q.shape == (scene.plant.num_positions(scene.instance),)
    query = scene.pose(**mannequin.SITTING)
    for side in ("left", "right"):
        hip, knee, ankle = (scene.p_W(f"{j}_{side}") for j in ("hip", "knee", "ankle"))
        # Thigh horizontal and forward, shank vertical.
        assert knee[2] == pytest.approx(hip[2], abs=1e-9)
        assert knee[0] - hip[0] == pytest.approx(0.42, abs=1e-9)
        np.testing.assert_allclose(ankle[:2], knee[:2], atol=1e-9)
        assert hip[2] == pytest.approx(0.50, abs=1e-9)
        thigh_axis = scene.R_W(f"thigh_{side}")[:, 2]
        np.testing.assert_allclose(thigh_axis, [-1, 0, 0], atol=1e-9)
        # Soles on the floor; the seat is under the thighs at about 0.43 m.
        (foot,) = scene.geometries(Role.kProximity)[f"foot_{side}"]
        assert scene.z_range(query, foot)[0] == pytest.approx(0.0, abs=1e-9)
        (thigh,) = scene.geometries(Role.kProximity)[f"thigh_{side}"]
        assert scene.z_range(query, thigh)[0] == pytest.approx(0.43, abs=0.02)
    lowest = min(scene.z_range(query, ids[0])[0]
                 for ids in scene.geometries(Role.kProximity).values())
    assert lowest == pytest.approx(0.0, abs=1e-9)


def test_keypoint_frames_standing(scene):
    scene.pose()
    p = {kp: scene.p_W(kp) for kp in KEYPOINTS}
    assert p["head"][2] > p["neck"][2] > p["chest_center"][2] > p["pelvis_center"][2]
    assert p["shoulder_left"][2] > p["elbow_left"][2] > p["wrist_left"][2] > p["hand_left"][2]
    assert p["hip_left"][2] > p["knee_left"][2] > p["ankle_left"][2] > 0
    assert p["shoulder_left"][2] == pytest.approx(1.43, abs=0.02)
    assert p["hip_left"][2] == pytest.approx(0.92, abs=0.02)
    assert p["knee_left"][2] == pytest.approx(0.50, abs=0.02)
    assert p["ankle_left"][2] == pytest.approx(0.08, abs=0.02)
    assert p["shoulder_left"][1] - p["shoulder_right"][1] == pytest.approx(0.39, abs=0.02)
    assert p["elbow_left"][2] - p["wrist_left"][2] == pytest.approx(0.26, abs=0.01)
    for kp in KEYPOINTS:
        if kp.endswith("_left"):
            mirror = p[kp.replace("_left", "_right")]
            assert p[kp][1] > 0 > mirror[1], kp
            np.testing.assert_allclose(p[kp], mirror * [1, -1, 1], atol=1e-12, err_msg=kp)
        elif not kp.endswith("_right"):
            assert p[kp][1] == pytest.approx(0.0, abs=1e-12), kp
    # The chest centre lies in the front half of the upper torso.
    assert p["chest_center"][0] > 0


def test_joint_names(scene):
    names = [scene.plant.get_joint(j).name() for j in scene.plant.GetJointIndices(scene.instance)]
    assert names == list(mannequin.joint_names())
    for name in names:
        joint = scene.plant.GetJointByName(name, scene.instance)
        assert joint.num_positions() == 1, name
        assert joint.position_lower_limits()[0] <= 0 <= joint.position_upper_limits()[0], name
        assert joint.velocity_upper_limits()[0] > 0, name
        parent = joint.parent_body().name()
        if name == "base_x":
            assert joint.parent_body().index() == scene.plant.world_body().index()
        else:
            assert parent != "world", name
    pelvis_height = scene.plant.GetJointByName("pelvis_height", scene.instance)
    assert pelvis_height.position_lower_limits()[0] == pytest.approx(-0.6)
    assert pelvis_height.position_upper_limits()[0] == pytest.approx(0.05)


@pytest.mark.parametrize("side, sign", [("left", 1.0), ("right", -1.0)])
def test_limb_sign_conventions(scene, side, sign):
    half_pi = math.pi / 2
    scene.pose(**{f"shoulder_{side}_flexion": half_pi})
    shoulder = scene.p_W(f"shoulder_{side}")
    np.testing.assert_allclose(scene.p_W(f"elbow_{side}") - shoulder, [0.30, 0, 0], atol=1e-9)
    scene.pose(**{f"shoulder_{side}_abduction": half_pi})
    np.testing.assert_allclose(scene.p_W(f"elbow_{side}") - shoulder, [0, sign * 0.30, 0],
                               atol=1e-9)
    scene.pose(**{f"elbow_{side}": half_pi})
    np.testing.assert_allclose(scene.p_W(f"wrist_{side}") - scene.p_W(f"elbow_{side}"),
                               [0.26, 0, 0], atol=1e-9)
    # Internal rotation swings the flexed forearm towards the belly.
    scene.pose(**{f"elbow_{side}": half_pi, f"shoulder_{side}_rotation": 0.5})
    assert sign * (scene.p_W(f"wrist_{side}")[1] - shoulder[1]) < -0.1
    # Wrist flexion moves the palm (hand centre) towards the body.
    scene.pose(**{f"wrist_{side}": 0.5})
    assert sign * (scene.p_W(f"hand_{side}")[1] - shoulder[1]) < -0.03
    hip = scene.p_W(f"hip_{side}")
    scene.pose(**{f"hip_{side}_flexion": half_pi})
    np.testing.assert_allclose(scene.p_W(f"knee_{side}") - hip, [0.42, 0, 0], atol=1e-9)
    scene.pose(**{f"hip_{side}_abduction": 0.5})
    assert sign * (scene.p_W(f"knee_{side}")[1] - hip[1]) > 0.15
    scene.pose(**{f"knee_{side}": half_pi})
    np.testing.assert_allclose(scene.p_W(f"ankle_{side}") - scene.p_W(f"knee_{side}"),
                               [-0.42, 0, 0], atol=1e-9)


def test_trunk_and_base_sign_conventions(scene):
    scene.pose()
    neck0, head0, chest0 = scene.p_W("neck"), scene.p_W("head"), scene.p_W("chest_center")
    scene.pose(lumbar_pitch=0.5)
    assert scene.p_W("neck")[0] > neck0[0] + 0.1
    scene.pose(lumbar_roll=0.3)
    assert scene.p_W("neck")[1] < -0.1
    scene.pose(lumbar_yaw=0.5)
    assert scene.p_W("chest_center")[1] > 0.02
    scene.pose(neck_pitch=0.5)
    assert scene.p_W("head")[0] > head0[0] + 0.05
    assert scene.R_W("head")[2, 0] < -0.4  # the face's direction +x tips down
    scene.pose(neck_yaw=0.5)
    assert scene.R_W("head")[1, 0] > 0.4  # the face turns left
    scene.pose(base_x=1.0, base_y=-2.0, base_yaw=math.pi / 2, pelvis_height=-0.1)
    np.testing.assert_allclose(scene.p_W("chest_center"),
                               [1.0 - chest0[1], -2.0 + chest0[0], chest0[2] - 0.1], atol=1e-9)


def test_pose_vector_rejects_unknown_joints_and_limits(scene):
    with pytest.raises(ValueError, match="elbow_middle"):
        mannequin.pose_vector(scene.plant, scene.instance, elbow_middle=0.1)
    with pytest.raises(ValueError, match="knee_left"):
        mannequin.pose_vector(scene.plant, scene.instance, knee_left=-0.5)
    q = mannequin.pose_vector(scene.plant, scene.instance, knee_left=1.0, base_x=2.0)
    assert q.shape == (scene.plant.num_positions(scene.instance),)
    assert sorted(q[q != 0]) == [1.0, 2.0]
    np.testing.assert_array_equal(mannequin.standing_pose(scene.plant, scene.instance),
                                  np.zeros(len(q)))


@pytest.mark.parametrize("pose", ["standing", "sitting"])
def test_no_self_collision(scene, pose):
    query = scene.pose(**(mannequin.SITTING if pose == "sitting" else mannequin.STANDING))
    assert query.ComputePointPairPenetration() == []
    proximity = [ids[0] for ids in scene.geometries(Role.kProximity).values()]
    for i, a in enumerate(proximity):
        for b in proximity[i + 1:]:
            assert scene.inspector.CollisionFiltered(a, b)
    # The parts do overlap (so the empty result above is the filter's work): the face is sunk
    # into the skull.
    (skull,) = scene.geometries(Role.kProximity)["skull"]
    (face,) = scene.geometries(Role.kProximity)["face"]
    assert query.ComputeSignedDistancePairClosestPoints(skull, face).distance < -0.01


def test_second_mannequin_gets_its_own_name_and_labels():
    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    first = mannequin.add_mannequin(plant, scene_graph)
    second = mannequin.add_mannequin(plant, model_name="worker_2")
    assert plant.GetModelInstanceName(first) == "mannequin"
    assert plant.GetModelInstanceName(second) == "worker_2"
    with pytest.raises(RuntimeError, match="worker_2"):
        mannequin.add_mannequin(plant, model_name="worker_2")
    inspector = scene_graph.model_inspector()
    regions = mannequin.region_geometries(plant, inspector, second, Role.kPerception)
    assert len(regions) == len(MANNEQUIN_PARTS)
    for geometry_id, region in regions.items():
        assert inspector.GetName(geometry_id).startswith("worker_2::")
        label = inspector.GetPerceptionProperties(geometry_id).GetProperty("label", "id")
        assert label == RenderLabel(region.label)


def test_geometry_without_region_is_refused_by_name(tmp_path, monkeypatch):
    text = model_paths.resolve_url(model_paths.MANNEQUIN_URL).read_text()
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace('<visual name="face">', '<visual name="nose">'))
    monkeypatch.setattr(model_paths, "MANNEQUIN_URL", bad.as_uri())
    with pytest.raises(ValueError, match="nose"):
        mannequin.add_mannequin(MultibodyPlant(0.0), SceneGraph())


def test_loads_without_scene_graph():
    plant = MultibodyPlant(0.0)
    instance = mannequin.add_mannequin(plant)
    plant.Finalize()
    assert plant.num_positions(instance) == len(mannequin.joint_names())
    assert plant.CalcTotalMass(plant.CreateDefaultContext(), [instance]) == pytest.approx(75.0,
                                                                                          rel=0.01)


def _camera_image(scene, query, p_WC, facing):
    """A 160x120 label image from a camera at p_WC looking along world `facing` (±x)."""
    info = CameraInfo(width=160, height=120, fov_y=math.radians(45))
    core = RenderCameraCore(RENDERER, info, ClippingRange(0.1, 10.0), RigidTransform())
    z = np.array(facing, dtype=float)
    y = np.array([0.0, 0.0, -1.0])  # image down
    R_WC = RotationMatrix(np.column_stack([np.cross(y, z), y, z]))
    X_WC = RigidTransform(R_WC, p_WC)
    image = query.RenderLabelImage(ColorRenderCamera(core), scene.inspector.world_frame_id(), X_WC)
    labels = np.asarray(image.data)[:, :, 0]

    def label_at(p_W):
        p_C = X_WC.inverse() @ np.asarray(p_W)
        u = info.focal_x() * p_C[0] / p_C[2] + info.center_x()
        v = info.focal_y() * p_C[1] / p_C[2] + info.center_y()
        return region_of_label(labels[int(round(v)), int(round(u))])

    return labels, label_at


def test_label_image_front_and_back(scene):
    query = scene.pose()
    labels, label_at = _camera_image(scene, query, [2.5, 0, 0.9], [-1, 0, 0])
    counts = Counter(int(x) for x in labels.ravel())
    assert set(counts) <= {int(RenderLabel.kEmpty)} | {r.label for r in BodyRegion}
    seen = {region_of_label(x) for x in counts} - {None}
    assert seen >= {BodyRegion.FACE, BodyRegion.SKULL_FOREHEAD, BodyRegion.CHEST,
                    BodyRegion.ABDOMEN, BodyRegion.PELVIS, BodyRegion.UPPER_ARMS,
                    BodyRegion.LOWER_ARMS, BodyRegion.HANDS, BodyRegion.THIGHS,
                    BodyRegion.LOWER_LEGS, BodyRegion.BACK_SHOULDERS}
    assert counts[BodyRegion.FACE.label] >= 20
    assert label_at([0.11, 0, 1.59]) is BodyRegion.FACE
    assert label_at(scene.p_W("chest_center")) is BodyRegion.CHEST
    assert label_at(scene.p_W("pelvis_center")) is BodyRegion.PELVIS

    labels, label_at = _camera_image(scene, query, [-2.5, 0, 0.9], [1, 0, 0])
    assert label_at(scene.p_W("chest_center")) is BodyRegion.BACK_SHOULDERS
    assert label_at([0.0, 0, 1.15]) is BodyRegion.BACK_SHOULDERS  # the lower back
    assert label_at(scene.p_W("head")) is BodyRegion.SKULL_FOREHEAD
    back = {region_of_label(int(x)) for x in labels.ravel()}
    assert BodyRegion.CHEST not in back and BodyRegion.ABDOMEN not in back
