import numpy as np
import pytest

from hrsf_drake import cell_model
from hrsf_drake.scenario import PathConfig, RobotConfig
from hrsf_drake.screwing_path import (
    PathPlanningError, plan_screwing_path, segment_duration, solve_tcp_ik)


@pytest.fixture(scope="module")
def path():
    return plan_screwing_path(PathConfig(), RobotConfig())


def test_waypoints_follow_the_papers_task(path):
    names = [w.name for w in path.waypoints]
    assert names == ["home",
                     "above_screw_1", "screw_1", "above_screw_1",
                     "above_screw_2", "screw_2", "above_screw_2",
                     "above_screw_3", "screw_3", "above_screw_3", "home"]
    assert [w.dwell for w in path.waypoints if w.dwell] == [4.0, 4.0, 4.0]
    np.testing.assert_array_equal(path.waypoints[-1].q, path.home)


def test_waypoints_put_the_tool_on_the_screws(path):
    plant, _ = cell_model.make_control_plant()
    context = plant.CreateDefaultContext()
    tcp = plant.GetFrameByName(cell_model.TCP_FRAME)
    for waypoint in path.waypoints[1:-1]:
        plant.SetPositions(context, waypoint.q)
        X_WT = tcp.CalcPoseInWorld(context)
        screw = waypoint.name.removeprefix("above_")
        X_WS = plant.GetFrameByName(screw).CalcPoseInWorld(context)
        height = 0.10 if waypoint.name.startswith("above_") else 0.0
        np.testing.assert_allclose(X_WT.translation(),
                                   X_WS.translation() + [0, 0, height], atol=2e-4)
        # The tool points down, into the screw.
        assert X_WT.rotation().col(2) @ [0, 0, -1] > np.cos(2e-3)
        assert np.all(waypoint.q <= plant.GetPositionUpperLimits() + 1e-9)
        assert np.all(waypoint.q >= plant.GetPositionLowerLimits() - 1e-9)


def test_nominal_timing_respects_the_joint_limits(path):
    robot = RobotConfig()
    plant, _ = cell_model.make_control_plant()
    trajectory = path.nominal_trajectory()
    assert trajectory.end_time() == pytest.approx(path.nominal_duration)
    times = np.linspace(0, trajectory.end_time(), 4000)
    v = np.column_stack([trajectory.derivative(1).value(t).ravel() for t in times])
    limit = plant.GetVelocityUpperLimits() * robot.joint_speed_fraction
    assert np.all(np.abs(v).max(axis=1) <= limit * (1 + 1e-6))
    # ... and some joint reaches its limit (the timing is not needlessly slow).
    assert np.any(np.abs(v).max(axis=1) > 0.95 * limit)
    # The dwells hold still.
    times_, samples, names = path.knots()
    i = names.index("screw_1")
    assert names[i + 1] == "screw_1" and times_[i + 1] - times_[i] == pytest.approx(4.0)
    mid = 0.5 * (times_[i] + times_[i + 1])
    np.testing.assert_allclose(trajectory.value(mid).ravel(), samples[:, i])
    held = path.nominal_trajectory(hold=2.0)
    np.testing.assert_allclose(held.value(held.end_time()).ravel(), path.home, atol=1e-12)


def test_segment_duration():
    v = np.ones(7)
    a = np.full(7, 100.0)
    dq = np.zeros(7)
    dq[2] = 1.0
    assert segment_duration(np.zeros(7), dq, v, a) == pytest.approx(1.5)
    a = np.full(7, 1.0)
    assert segment_duration(np.zeros(7), dq, v, a) == pytest.approx(np.sqrt(6.0))
    assert segment_duration(np.zeros(7), np.zeros(7), v, a) == pytest.approx(0.2)


def test_planning_errors_name_the_problem():
    with pytest.raises(PathPlanningError, match="no frame named 'screw_9'"):
        plan_screwing_path(PathConfig(screws=["screw_9"]), RobotConfig())
    with pytest.raises(PathPlanningError, match="outside their position limits"):
        plan_screwing_path(PathConfig(home=[0, 3.0, 0, 0, 0, 0, 0]), RobotConfig())
    # A target 2 m above the table is out of the iiwa's reach.
    plant, _ = cell_model.make_control_plant()
    with pytest.raises(PathPlanningError, match="'sky'.*reach"):
        solve_tcp_ik(plant, plant.CreateDefaultContext(), p_WT=np.array([0.5, 0.0, 3.0]),
                     z_W=np.array([0, 0, -1.0]), q_guess=np.zeros(7), name="sky")
