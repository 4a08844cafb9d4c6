"""Coverage of the cell (hrsf_drake/coverage/, diagrams/cell_coverage.py, diagrams/coverage_maps.py): the monitored, guarded
and reachable floor, the S_p envelope and the study's refusal of a blind spot."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from hrsf_drake import coverage
from hrsf_drake.cell_config import CellConfig, GuardConfig, default_guards
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.coverage import CoverageError, CoverageMap, FloorGrid, MonitoredArea
from hrsf_drake.scenario import load_scenario

SCENARIOS = "sims/scenarios.yaml"
BLIND_SPOT = "{human: {work_spot: [-0.75, -0.55], cooperation_spot: [-0.75, -0.55]}}"


def _down_camera(height: float) -> np.ndarray:
    """A camera at (0, 0, height) looking straight down (z_C = -z_W, x_C = x_W, y_C = -y_W)."""
    return RigidTransform(RotationMatrix(np.diag([1.0, -1.0, -1.0])), [0, 0, height]).GetAsMatrix4()


def test_monitored_cells_of_a_hand_placed_camera_match_the_hand_calculation():
    # 4.1 m up, 90 x 90 degrees: the column's top (2 m, 2.1 m below the lens) is in view where
    # |x|, |y| <= 2.1 m * tan(45 deg) = 2.1 m, the floor (4.1 m below) out to 4.1 m: the top
    # limits it. A 0.5 m cell counts where its centre and corners are in view: centres within
    # 2.1 - 0.25 m, the 8 x 8 cells around the origin.
    grid = FloorGrid.from_extent([-4, 4, -4, 4], 0.5)
    mask = coverage.camera_monitored(grid, _down_camera(4.1), math.pi / 2, math.pi / 2)
    c = grid.centers()
    expected = (np.abs(c[..., 0]) <= 1.85) & (np.abs(c[..., 1]) <= 1.85)
    assert mask.sum() == 64
    np.testing.assert_array_equal(mask, expected)
    # A narrower horizontal view: |x| <= 2.1 m tan(30 deg) = 1.212 m: the cells centred at
    # +-0.25 and +-0.75 m (corners at 1.0 m), not those at +-1.25 m.
    mask = coverage.camera_monitored(grid, _down_camera(4.1), math.radians(60), math.pi / 2)
    np.testing.assert_array_equal(mask, expected & (np.abs(c[..., 0]) <= 0.75))
    assert mask.sum() == 4 * 8
    # 9 m up the floor lies at a depth of 9 m, beyond the valid 8 m: nothing is monitored.
    assert not coverage.camera_monitored(grid, _down_camera(9.0), math.pi / 2,
                                         math.pi / 2).any()
    # 2.3 m up, the column's top is 0.3 m from the lens: too near (< 0.5 m).
    assert not coverage.camera_monitored(grid, _down_camera(2.3), math.pi / 2,
                                         math.pi / 2).any()


def test_scanner_field_cells():
    grid = FloorGrid.from_extent([-2, 2, -2, 2], 0.1)
    angles = np.radians(np.arange(-90, 90.5, 0.5))
    directions = np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
    field = np.full(len(angles), 1.0)
    static = np.where(np.abs(angles) < 0.1, 0.5, np.inf)  # a post 0.5 m ahead shadows +-5.7 deg
    mask = coverage.scanner_monitored(grid, np.zeros(3), directions, field, static)
    area = MonitoredArea(grid, mask)
    assert area.is_monitored([0.45, 0.55]) and area.is_monitored([0.05, -0.85])
    assert not area.is_monitored([-0.5, 0.0])  # behind the scanner
    assert not area.is_monitored([0.95, 0.45])  # beyond the field
    assert not area.is_monitored([0.75, 0.0])  # in the post's shadow


def test_distance_to_edge_is_signed():
    grid = FloorGrid.from_extent([-2, 2, -2, 2], 0.1)
    c = grid.centers()
    area = MonitoredArea(grid, (np.abs(c[..., 0]) < 1) & (np.abs(c[..., 1]) < 1), "test")
    assert area.distance_to_edge([0.0, 0.0]) == pytest.approx(1.0)
    assert area.distance_to_edge([0.8, 0.0]) == pytest.approx(0.2)
    assert area.distance_to_edge([1.5, 0.0]) == pytest.approx(-0.5)
    np.testing.assert_allclose(area.distance_to_edge(np.array([[0.0, 0.9], [0.0, -1.3]])),
                               [0.1, -0.3])
    assert area.is_monitored([0.5, 0.5]) and not area.is_monitored([5.0, 0.0])
    assert MonitoredArea(grid, np.zeros(grid.shape, bool)).distance_to_edge([0, 0]) == -np.inf


def _box_cell(guards, *, spots=None, monitored=None, s_p=1.0):
    """A robot hull at the origin (0.2 m square), a camera that sees x >= 1.5 m, the guards."""
    grid = FloorGrid.from_extent([-3, 3, -3, 3], 0.1)
    c = grid.centers()
    hull = (np.abs(c[..., 0]) < 0.2) & (np.abs(c[..., 1]) < 0.2)
    guarded = coverage.guard_cells(grid, guards)
    seen = c[..., 0] >= 1.5 if monitored is None else monitored
    return CoverageMap("oracle_test", grid, MonitoredArea(grid, seen, "camera"), guarded, hull,
                       coverage.walking_distance(grid, hull, guarded), s_p,
                       spots or {"start": (2.5, 0.0)},
                       [(tuple(g.start), tuple(g.end)) for g in guards])


def _fences(points):
    return [GuardConfig(start=list(a), end=list(b)) for a, b in zip(points, points[1:])]


CLOSED = [(1.5, 1.5), (-1.5, 1.5), (-1.5, -1.5), (1.5, -1.5)]  # open towards +x (the camera)


def test_a_closed_cell_passes_and_a_hole_in_its_guards_is_found():
    coverage.check_coverage(_box_cell(_fences(CLOSED)))
    # Remove a metre of the back fence: the worker walks in from behind unseen.
    holed = _fences(CLOSED[:2]) + _fences([(-1.5, 0.5), (-1.5, -1.5), (1.5, -1.5)])
    with pytest.raises(CoverageError, match=r"oracle_test.*can reach \(-?[0-9.]+, -?[0-9.]+\)"):
        coverage.check_coverage(_box_cell(holed))
    # A hole further away than S_p from the hull is no danger (walking distance > 1 m).
    far = _fences([(1.5, 2.5), (-2.5, 2.5), (-2.5, -2.5), (1.5, -2.5)])
    coverage.check_coverage(_box_cell(far + [GuardConfig(start=[-2.5, 2.5], end=[-2.5, 0.5])]))


def test_walking_distance_goes_around_guards():
    grid = FloorGrid.from_extent([-3, 3, -3, 3], 0.1)
    c = grid.centers()
    source = (np.abs(c[..., 0] + 1.0) < 0.06) & (np.abs(c[..., 1]) < 0.06)  # the cell at (-1, 0)
    wall = coverage.guard_cells(grid, [GuardConfig(start=[0, -1], end=[0, 1])])
    d = coverage.walking_distance(grid, source, wall)
    i, j, _ = grid.index([[1.05, 0.05]])
    straight = 2.1
    assert d[i[0], j[0]] > straight + 0.5  # around the wall's end, not through it
    assert np.isinf(d[wall]).all()


def test_worker_spot_in_a_guard_and_a_walk_through_a_guard_are_refused():
    guards = _fences(CLOSED)
    with pytest.raises(CoverageError, match=r"human.work_spot \[-1.5, 0.0\].*inside a guard"):
        coverage.check_coverage(_box_cell(guards, spots={"start": (2.5, 0.0),
                                                         "work_spot": (-1.5, 0.0)}))
    # Every cell seen, so only the walk from outside to a spot behind the back fence is wrong.
    grid = FloorGrid.from_extent([-3, 3, -3, 3], 0.1)
    with pytest.raises(CoverageError, match=r"walk from human.start .* crosses cell.guards\[1\]"):
        coverage.check_coverage(_box_cell(guards, monitored=np.ones(grid.shape, bool),
                                          spots={"start": (-2.5, 0.0), "work_spot": (0.5, 0.5)}))


def test_guard_schema_errors_name_the_field():
    with pytest.raises(ConfigError, match=r"cell.guards\[0\].kind"):
        load_scenario(scenario_text="{cell: {guards: [{kind: gate}]}}")
    with pytest.raises(ConfigError, match=r"cell.guards\[1\].height"):
        load_scenario(scenario_text="{cell: {guards: [{}, {height: 0.1}]}}")
    with pytest.raises(ConfigError, match=r"cell.guards\[0\].end"):
        load_scenario(scenario_text="{cell: {guards: [{start: [1, 1], end: [1, 1]}]}}")
    with pytest.raises(ConfigError, match=r"cell.grid_extent"):
        load_scenario(scenario_text="{cell: {grid_extent: [1, 0, 0, 1]}}")
    assert load_scenario().cell.guards == default_guards()
    assert load_scenario(scenario_text="{cell: {guards: []}}").cell.guards == []


# The study's cell (these build the models: a few seconds each).

@pytest.mark.parametrize("name", ["default", "paper", "iso_speeds", "sitting", "quick",
                                  "measured", "fast_perception", "contact", "paper_cell",
                                  "directed_speeds"])
def test_every_named_scenario_is_covered(name):
    from hrsf_drake.diagrams.coverage_maps import study_coverage_maps
    for m in study_coverage_maps(load_scenario(filename=SCENARIOS, scenario_name=name)):
        coverage.check_coverage(m)
        assert m.envelope.any() and m.monitored.monitored.any()


def test_the_blind_spot_scenario_is_refused_by_the_study():
    from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
    from hrsf_drake.diagrams.approaches import parse_method
    setup = prepare_study(load_scenario(filename=SCENARIOS, scenario_name="quick",
                                        scenario_text=BLIND_SPOT))
    for name in ("oracle_body_part_segmentation", "oracle_pose_estimation", "laser_scanner"):
        with pytest.raises(CoverageError, match=rf"coverage of {name}: the worker can reach "
                                                r"\(-0.75, -0.55\) m \(human.work_spot"):
            build_hrsf_screwing_diagram(setup, parse_method(name))
    build_hrsf_screwing_diagram(setup, parse_method("no_safety"))  # needs no coverage


def test_a_hole_in_the_default_cells_fence_is_found():
    from hrsf_drake.diagrams.coverage_maps import study_coverage_maps
    guards = default_guards()
    guards[1].end = [0.0, 2.0]  # the left fence stops beside the robot
    scenario = load_scenario(filename=SCENARIOS, scenario_name="quick")
    scenario.cell = CellConfig(guards=guards)
    (camera,) = study_coverage_maps(scenario, ["oracle_body_part_segmentation"])
    with pytest.raises(CoverageError, match=r"can reach \((0\.[0-9]+|1\.[0-9]+), 2\.[0-9]+\)"):
        coverage.check_coverage(camera)


def test_the_cli_writes_a_png(tmp_path):
    from hrsf_drake.diagrams.coverage_maps import main

    out = tmp_path / "map.png"
    assert main(["--scenario_name", "quick", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = tmp_path / "blind.png"
    assert main(["--scenario_name", "quick", "--scenario_text", BLIND_SPOT,
                 "--out", str(out)]) == 1
    assert out.is_file()


def test_guards_are_cell_geometry_walls_render_as_cell_and_fences_are_mesh():
    from pydrake.geometry import Role
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from hrsf_drake.camera_config import CameraConfig
    from hrsf_drake.cell_model import add_robot_and_cell
    from hrsf_drake.diagrams.camera import add_camera
    from hrsf_drake.perception.ground_truth import label_mask, model_labels

    wall = GuardConfig(kind="wall", start=[2.5, -1.0], end=[2.5, 1.0], height=2.0)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    model = add_robot_and_cell(plant, CellConfig(guards=default_guards() + [wall]))
    plant.Finalize()
    camera = add_camera(builder, plant, scene_graph, CameraConfig())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    inspector = scene_graph.model_inspector()
    names = {role: [inspector.GetName(g) for g in inspector.GetAllGeometryIds(role)]
             for role in (Role.kProximity, Role.kIllustration, Role.kPerception)}
    fence = "cell::guard_0_fence_panel"
    assert fence in names[Role.kProximity] and fence in names[Role.kIllustration]
    assert fence not in names[Role.kPerception]  # a wire mesh: sub-pixel for the camera
    assert "cell::guard_3_wall_panel" in names[Role.kPerception]
    # The wall's middle, seen by the camera, carries the cell's label (the known-scene filter).
    X_WC = plant.GetFrameByName("camera_mount").CalcPoseInWorld(
        plant.GetMyContextFromRoot(context))
    p_C = X_WC.inverse().multiply([2.475, 0.3, 1.2])  # on the wall's face towards the camera
    u, v = np.round(camera.intrinsics.project(p_C)[0])
    sensor_context = camera.sensor.GetMyContextFromRoot(context)
    depth = camera.depth_image.Eval(sensor_context).data[:, :, 0]
    assert depth[int(v), int(u)] == pytest.approx(p_C[2], abs=0.02)  # the wall, not the floor
    label = camera.label_image.Eval(sensor_context).data[:, :, 0]
    known = label_mask(label, model_labels(plant, (model.robot, model.cell)))
    assert known[int(v), int(u)]
    assert known[int(v) - 3:int(v) + 4, int(u) - 3:int(u) + 4].all()
