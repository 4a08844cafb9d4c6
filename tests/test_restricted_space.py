"""The task's restricted space encloses every point the robot's spheres sweep along the path."""

import numpy as np
import pytest

from conftest import ROOT
from hrsf_drake.cell_model import TCP_FRAME, robot_base_position
from hrsf_drake.diagrams.study_setup import prepare_study
from hrsf_drake.path_speed import RobotKinematics
from hrsf_drake.restricted_space import task_restricted_space
from hrsf_drake.scenario import load_scenario


@pytest.fixture(scope="module")
def setup():
    return prepare_study(load_scenario(filename=ROOT / "sims" / "scenarios.yaml",
                                       scenario_name="default"))


def _base(plant):
    return robot_base_position(plant)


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
    # The task's reach is well inside the iiwa's full reach (the scanner's old hazard radius).
    assert 0.5 < fine.radius < 1.2


def test_bad_arguments_are_refused(setup):
    plant = setup.robot_model.plant
    kinematics = RobotKinematics(plant, setup.spheres)
    with pytest.raises(ValueError, match="step"):
        task_restricted_space(plant, kinematics, setup.spheres, setup.geometric_path,
                              setup.speed_table, _base(plant), step=0.0)
    with pytest.raises(ValueError, match="base_W"):
        task_restricted_space(plant, kinematics, setup.spheres, setup.geometric_path,
                              setup.speed_table, [0.0, np.nan, 0.0])


@pytest.mark.parametrize("text, radius", [
    # declared restricted space, plus half a 0.1 m floor cell's diagonal (the contour margin)
    ("{cell: {restricted_space_radius: 0.9}}", 0.9 + 0.05 * np.sqrt(2)),
    ("{cell: {restricted_space_radius: 0.9, grid_resolution: 0.2}}", 0.9 + 0.1 * np.sqrt(2)),
    ("{scanner: {hazard_radius: 1.2}}", 1.2)])  # a configured hazard radius wins, as it is
def test_the_scanner_field_is_the_restricted_space_grown_by_s(text, radius):
    from hrsf_drake.diagrams.approaches import parse_method
    from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram

    scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="quick",
                             scenario_text=text)
    setup = prepare_study(scenario)
    geometry = build_hrsf_screwing_diagram(setup, parse_method("laser_scanner"), 0).systems[
        "scanner_geometry"]
    # By hand. ISO 13855 parallel approach with SICK's supplement: S = 1.6 m/s (T_M + T_S) + C + Z_G,
    # C = max(0.85, 1.2 - 0.4 H); T_M = t_Adj + one control period + T_s.
    safety, config = scenario.safety, scenario.scanner
    plant = setup.robot_model.plant
    X_WS = plant.GetFrameByName("laser_scanner").CalcPoseInWorld(plant.CreateDefaultContext())
    height = X_WS.translation()[2]
    t_m = safety.plc_delay + safety.control_period + setup.stopping_time
    s = 1.6 * (t_m + config.response_time) + max(0.85, 1.2 - 0.4 * height) + 0.1
    assert geometry.field_distance == pytest.approx(s, abs=1e-12)
    # Each beam (origin o, unit direction u, horizontal) leaves the disc of radius R = r + S about
    # the base axis c at t = b + sqrt(b^2 - |o - c|^2 + R^2), b = u . (c - o), capped at the range.
    c = _base(plant)
    o, u = geometry.origin_W, geometry.directions_W
    oc = (c - o)[:2]
    b = u[:, :2] @ oc
    exit_ = b + np.sqrt(b ** 2 - oc @ oc + (radius + s) ** 2)
    np.testing.assert_allclose(geometry.field, np.minimum(exit_, config.max_range), atol=1e-9)


def test_the_default_field_comes_from_the_task_and_only_its_contour_margin_lets_it_see_all():
    """By default the field is the task's own restricted space (0.73 m) grown by S and by the
    contour margin, and the coverage check passes. Without the margin (the same radius declared as
    the hazard radius) the field leaves floor cells at its edge, inside the scanner's S_p envelope,
    that it does not wholly see, and the coverage check refuses it."""
    from hrsf_drake.coverage import CoverageError
    from hrsf_drake.diagrams.approaches import parse_method
    from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram
    from hrsf_drake.diagrams.study_setup import (
        field_contour_margin, scanner_hazard_radius, task_space)

    scenarios = ROOT / "sims" / "scenarios.yaml"
    setup = prepare_study(load_scenario(filename=scenarios, scenario_name="quick"))
    task = task_space(setup).radius
    assert task == pytest.approx(0.730, abs=0.005)
    assert scanner_hazard_radius(setup) == task + field_contour_margin(setup)
    build_hrsf_screwing_diagram(setup, parse_method("laser_scanner"), 0)  # coverage passes
    bare = prepare_study(load_scenario(filename=scenarios, scenario_name="quick",
                                       scenario_text=f"{{scanner: {{hazard_radius: {task!r}}}}}"))
    with pytest.raises(CoverageError, match="laser_scanner.*without being seen by the laser"):
        build_hrsf_screwing_diagram(bare, parse_method("laser_scanner"), 0)


def test_bad_restricted_space_fields_are_refused():
    from hrsf_drake.config_loading import ConfigError

    for text, field in (("{cell: {restricted_space_radius: -1.0}}", "restricted_space_radius"),
                        ("{scanner: {hazard_radius: 0.0}}", "hazard_radius")):
        with pytest.raises(ConfigError, match=field):
            load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="quick",
                          scenario_text=text)


def test_the_paper_scenarios_smaller_s_needs_a_larger_restricted_space():
    """With T_s = 0 (`paper`) the scanner's S is smaller, and a field around the task's own
    restricted space leaves a corridor along the right fence into S_p; the scenario's 0.9 m
    closes it (sims/scenarios.yaml says so)."""
    from hrsf_drake import coverage
    from hrsf_drake.diagrams.coverage_maps import study_coverage_maps

    def scanner_map(text):
        scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="paper",
                                 scenario_text=text)
        (scanner,) = study_coverage_maps(scenario, ["laser_scanner"])
        return scanner

    coverage.check_coverage(scanner_map("{}"))
    with pytest.raises(coverage.CoverageError, match=r"\(-0.55, -1.55\) m"):
        coverage.check_coverage(scanner_map("{cell: {restricted_space_radius: null}}"))
