"""The task's restricted space encloses every point the robot's spheres sweep along the path."""

import numpy as np
import pytest

from conftest import ROOT
from hrsf_drake.cell_model import TCP_FRAME
from hrsf_drake.diagrams.study_setup import prepare_study
from hrsf_drake.path_speed import RobotKinematics
from hrsf_drake.restricted_space import task_restricted_space
from hrsf_drake.scenario import load_scenario


@pytest.fixture(scope="module")
def setup():
    return prepare_study(load_scenario(filename=ROOT / "sims" / "scenarios.yaml",
                                       scenario_name="default"))


def _base(plant):
    return plant.GetFrameByName("robot_base").CalcPoseInWorld(
        plant.CreateDefaultContext()).translation()


def _space(setup, step):
    plant = setup.robot_model.plant
    return task_restricted_space(plant, RobotKinematics(plant, setup.spheres), setup.spheres,
                                 setup.geometric_path, setup.speed_table, _base(plant), step=step)


def test_the_restricted_space_holds_the_swept_spheres_and_the_tool(setup):
    coarse = _space(setup, 0.05)
    plant, spheres = setup.robot_model.plant, setup.spheres
    kinematics = RobotKinematics(plant, spheres)
    base = _base(plant)
    context = plant.CreateDefaultContext()
    path = setup.geometric_path
    tcp = plant.GetFrameByName(TCP_FRAME)
    reach = 0.0
    # A grid five times finer, offset from the coarse one: every sphere stays inside.
    for s in np.linspace(0.0, path.s_end, int(path.s_end / 0.01) + 1) + 0.003:
        plant.SetPositions(context, path.evaluate(min(s, path.s_end))[0])
        centres = spheres.centers_W(*kinematics.poses(context))
        horizontal = np.hypot(*(centres[:, :2] - base[:2]).T) + spheres.radii
        assert np.all(horizontal <= coarse.radius)
        assert np.all(centres[:, 2] - spheres.radii >= coarse.z_min)
        assert np.all(centres[:, 2] + spheres.radii <= coarse.z_max)
        reach = max(reach, float(horizontal.max()))
        p_tcp = tcp.CalcPoseInWorld(context).translation()
        assert np.hypot(*(p_tcp[:2] - base[:2])) < coarse.radius  # the tool is inside
    # Tight: no more than the sampling margin above what the fine grid found.
    assert reach <= coarse.radius <= reach + coarse.sampling_margin + 1e-9
    fine = _space(setup, 0.002)
    assert fine.sampling_margin < coarse.sampling_margin
    assert fine.radius <= coarse.radius + 1e-9
    # The task's reach is well inside the robot's full reach (the scanner's old hazard radius).
    assert 0.5 < fine.radius < setup.scenario.scanner.hazard_radius


def test_bad_arguments_are_refused(setup):
    plant = setup.robot_model.plant
    kinematics = RobotKinematics(plant, setup.spheres)
    with pytest.raises(ValueError, match="step"):
        task_restricted_space(plant, kinematics, setup.spheres, setup.geometric_path,
                              setup.speed_table, _base(plant), step=0.0)
    with pytest.raises(ValueError, match="base_W"):
        task_restricted_space(plant, kinematics, setup.spheres, setup.geometric_path,
                              setup.speed_table, [0.0, np.nan, 0.0])
