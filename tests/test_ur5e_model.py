"""The authored UR5e (models/ur5e/) against UR's published DH parameters, masses and limits."""

import importlib.util
import io
import json
import math
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from hrsf_drake import iso15066, model_paths, robot_data
from hrsf_drake.iso15066 import cli
from hrsf_drake.robots import IIWA7, UR5E

GENERATOR = Path(__file__).resolve().parents[1] / "models" / "ur5e" / "make_ur5e.py"
# UR's DH parameters of the UR5e (d m, a m, alpha rad), transcribed here independently of the model.
DH = [(0.1625, 0, math.pi / 2), (0, -0.425, 0), (0, -0.3922, 0), (0.1333, 0, math.pi / 2),
      (0.0997, 0, -math.pi / 2), (0.0996, 0, 0)]
MASSES = [3.761, 8.058, 2.846, 1.37, 1.3, 0.365]
COMS = [(0, -0.02561, 0.00193), (0.2125, 0, 0.11336), (0.15, 0, 0.0265), (0, -0.0018, 0.01634),
        (0, 0.0018, 0.01634), (0, 0, -0.001159)]
EFFORTS = [150, 150, 150, 28, 28, 28]


def dh_frames(q) -> list[np.ndarray]:
    """F_0 .. F_6 of the standard DH chain, F_i = F_{i-1} Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)."""
    frames = [np.eye(4)]
    for theta, (d, a, alpha) in zip(q, DH):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        frames.append(frames[-1] @ np.array([[ct, -st * ca, st * sa, a * ct],
                                             [st, ct * ca, -ct * sa, a * st],
                                             [0, sa, ca, d], [0, 0, 0, 1]]))
    return frames


@pytest.fixture(scope="module")
def ur5e_plant():
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    model_paths.configure_parser(parser)
    (instance,) = parser.AddModels(url="package://hrsf_models/ur5e/ur5e.urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("ur5e_base_link"))
    plant.Finalize()
    return plant, instance


def test_the_committed_urdf_is_the_generators():
    spec = importlib.util.spec_from_file_location("make_ur5e", GENERATOR)
    generator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generator)
    committed = model_paths.resolve_url(UR5E.url).read_text()
    assert committed == generator.make_urdf(), "run models/ur5e/make_ur5e.py"
    assert "package://" not in committed and "drake_models" not in committed


def test_joints_and_limits(ur5e_plant):
    plant, instance = ur5e_plant
    assert plant.num_positions(instance) == plant.num_actuators() == 6
    assert [plant.get_joint(j).name() for j in plant.GetJointIndices(instance)
            if plant.get_joint(j).num_positions() == 1] == list(UR5E.joints)
    np.testing.assert_allclose(plant.GetPositionUpperLimits(), 2 * math.pi, atol=1e-8)
    np.testing.assert_allclose(plant.GetPositionLowerLimits(), -2 * math.pi, atol=1e-8)
    np.testing.assert_allclose(plant.GetVelocityUpperLimits(), math.pi, atol=1e-8)  # 180 deg/s
    np.testing.assert_allclose(plant.GetEffortUpperLimits(), EFFORTS)


@pytest.mark.parametrize("seed", [None, 1, 2])
def test_forward_kinematics_is_the_dh_chain(ur5e_plant, seed):
    """At q = 0 (and two random poses) joint i's axis is DH z_{i-1} through the origin of F_{i-1},
    the flange is F_6, and every link's centre of mass is UR's, placed by the DH frames."""
    plant, instance = ur5e_plant
    q = np.zeros(6) if seed is None else np.random.default_rng(seed).uniform(-np.pi, np.pi, 6)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, instance, q)
    F = dh_frames(q)
    for i, joint in enumerate(UR5E.joints):
        X_WJ = plant.GetJointByName(joint).frame_on_child().CalcPoseInWorld(context)
        np.testing.assert_allclose(X_WJ.translation(), F[i][:3, 3], atol=1e-9)
        np.testing.assert_allclose(X_WJ.rotation().matrix()[:, 2], F[i][:3, 2], atol=1e-9)
    X_WF = plant.GetFrameByName("ur5e_flange").CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WF.GetAsMatrix4(), F[6], atol=1e-9)
    for i, link in enumerate(UR5E.moving_links):
        body = plant.GetBodyByName(link)
        p_WC = body.EvalPoseInWorld(context) @ body.CalcCenterOfMassInBodyFrame(context)
        np.testing.assert_allclose(p_WC, (F[i + 1] @ [*COMS[i], 1])[:3], atol=1e-9)
    X_WT = plant.GetFrameByName("tcp").CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WT.GetAsMatrix4(),
                               (RigidTransform(X_WF.GetAsMatrix4()) @ RigidTransform(
                                   [0, 0, 0.21])).GetAsMatrix4(), atol=1e-9)
    if seed is None:
        # Stretched out: the flange 850 mm from the base axis, UR's published reach.
        p = X_WF.translation()
        np.testing.assert_allclose(p, [-0.8172, -0.2329, 0.0628], atol=1e-9)
        assert np.hypot(p[0], p[1]) == pytest.approx(0.850, abs=0.001)


def test_masses_payload_and_inertias_from_the_urdf(ur5e_plant):
    plant, instance = ur5e_plant
    assert [plant.GetBodyByName(b).default_mass() for b in UR5E.moving_links] == (
        pytest.approx(MASSES))
    assert robot_data.moving_mass(UR5E) == pytest.approx(sum(MASSES)) == pytest.approx(17.7)
    assert robot_data.payload(UR5E) == plant.GetBodyByName("tool").default_mass() == 1.0
    assert robot_data.payload(UR5E) <= 5.0  # the UR5e's rated payload
    robot = iso15066.pfl_robot(UR5E)
    assert robot.effective_mass == pytest.approx(17.7 / 2 + 1.0)
    text = model_paths.resolve_url(UR5E.url).read_text()
    assert "M = 17.7 kg" in text and "m_L = 1 kg" in text and "m_R = M/2 + m_L = 9.85 kg" in text
    for name in (*UR5E.moving_links, "tool"):
        inertia = plant.GetBodyByName(name).default_rotational_inertia().CopyToFullMatrix3()
        assert np.all(np.linalg.eigvalsh(inertia) > 0), name


def _cli(*args) -> str:
    out = io.StringIO()
    with redirect_stdout(out):
        assert cli.main(list(args)) == 0
    return out.getvalue()


def test_the_command_line_prints_the_ur5e_table_from_its_masses():
    data = json.loads(_cli("--robot", "ur5e", "--json"))
    iiwa = json.loads(_cli("--json"))
    assert data["robot"]["moving_mass_kg"] == pytest.approx(robot_data.moving_mass(UR5E))
    assert iiwa["robot"]["moving_mass_kg"] == pytest.approx(robot_data.moving_mass(IIWA7))
    ur5e_robot, iiwa_robot = iso15066.pfl_robot(UR5E), iso15066.pfl_robot(IIWA7)
    assert ur5e_robot.effective_mass != iiwa_robot.effective_mass
    for row, iiwa_row in zip(data["regions"], iiwa["regions"]):
        region = iso15066.BodyRegion(row["region"])
        for contact in iso15066.Contact:
            speed = row["speeds"][contact.value]["speed_m_per_s"]
            assert speed == pytest.approx(
                iso15066.allowed_speed(ur5e_robot, region, contact).speed)
            # The heavier UR5e (with the same tool) is allowed less speed in every region.
            assert speed < iiwa_row["speeds"][contact.value]["speed_m_per_s"]
    text = _cli("--robot", "ur5e")
    assert f"M = {ur5e_robot.moving_mass:.3f} kg" in text and "m_R = M/2 + m_L = 9.850 kg" in text
    assert text != _cli()
    # `python -m hrsf_drake.iso15066` runs the same command line.
    result = subprocess.run([sys.executable, "-m", "hrsf_drake.iso15066", "--robot", "ur5e"],
                            capture_output=True, text=True, check=True)
    assert result.stdout == text


def test_an_unknown_robot_is_named_in_the_error():
    err = io.StringIO()
    with redirect_stderr(err), pytest.raises(SystemExit) as exit_info:
        cli.main(["--robot", "ur10"])
    assert exit_info.value.code == 2
    assert "'ur10'" in err.getvalue() and "ur5e" in err.getvalue()


def test_the_model_ships_in_the_wheel():
    """pyproject's package data of hrsf_drake.models matches the UR5e's files."""
    import fnmatch
    import tomllib
    pyproject = tomllib.loads((GENERATOR.parents[2] / "pyproject.toml").read_text())
    patterns = pyproject["tool"]["setuptools"]["package-data"]["hrsf_drake.models"]
    for path in ("ur5e/ur5e.urdf", "ur5e/README.md"):
        assert any(fnmatch.fnmatch(path, p) for p in patterns), path
