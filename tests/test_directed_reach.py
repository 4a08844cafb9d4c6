"""Directed S_r and S_s (hrsf_drake/directed_reach.py and SeparationMonitor's `directed`): the
robot's travel towards each point, bounded from its path, against brute force and by hand."""

import numpy as np
import pytest

from hrsf_drake import hull as hull_math
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.body_slots import slot_of
from hrsf_drake.directed_reach import PathCuboids, closest_directions
from hrsf_drake.perception.types import BodyPoint, PerceptionOutput, PerceptionStatus
from hrsf_drake.systems.separation_monitor import SeparationMonitor, SsmParameters

BOX = np.array([0.0, 0.5, -0.5, 0.5, 0.8, 1.5])  # x_min, x_max, y_min, y_max, z_min, z_max


def _sliding(velocity, s_end=2.0, step=0.01, margin=0.0):
    """The cuboid BOX moving at `velocity` (m per unit s) along the grid of s."""
    s = np.arange(0.0, s_end + 1e-9, step)
    shift = np.outer(s, velocity)
    boxes = np.tile(BOX, (len(s), 1))
    boxes[:, 0::2] += shift
    boxes[:, 1::2] += shift
    return PathCuboids.from_boxes(s, boxes, margin)


def test_a_cuboid_moving_at_the_point_travels_v_t_and_one_moving_away_not_at_all():
    toward = _sliding([1.0, 0.0, 0.0])
    u = np.array([[1.0, 0.0, 0.0]])  # the point is in +x of the box
    travel = toward.travel(u, BOX, 0.0, np.array([[0.05, 0.3]]))
    # the last grid point at or after s + T: T rounded up to the grid
    np.testing.assert_allclose(travel, [[0.05, 0.3]], atol=1e-9)
    away = _sliding([-1.0, 0.0, 0.0], margin=0.004)
    np.testing.assert_allclose(away.travel(u, BOX, 0.0, np.array([[0.05, 0.3]])), [[0.004] * 2])
    sideways = _sliding([0.0, 1.0, 0.0])  # along y: an x-facing point sees no approach
    np.testing.assert_allclose(sideways.travel(u, BOX, 0.0, np.array([[0.3]])), [[0.0]])


def test_the_window_starts_where_the_robot_is_on_its_path():
    # At rest until s = 1, then towards +x at 1 m per unit s.
    s = np.arange(0.0, 3.0 + 1e-9, 0.01)
    shift = np.maximum(s - 1.0, 0.0)
    boxes = np.tile(BOX, (len(s), 1))
    boxes[:, 0:2] += shift[:, None]
    path = PathCuboids.from_boxes(s, boxes, 0.0)
    u = np.array([[1.0, 0.0, 0.0]])
    assert path.travel(u, BOX, 0.2, np.array([[0.5]]))[0, 0] == pytest.approx(0.0)
    assert path.travel(u, BOX, 0.8, np.array([[0.5]]))[0, 0] == pytest.approx(0.3)
    now = BOX + np.array([1.0, 1.0, 0, 0, 0, 0])  # at s = 2 the box has moved 1 m
    assert path.travel(u, now, 2.0, np.array([[0.5]]))[0, 0] == pytest.approx(0.5)


def test_the_bound_holds_for_every_point_and_path_against_brute_force():
    """dist(p, K(s')) >= dist(p, K_now) - D(p, T) for every s' in [s, s + T] on random paths."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        s = np.arange(0.0, 1.0 + 1e-9, 0.01)
        centres = np.cumsum(rng.normal(0, 0.02, (len(s), 3)), axis=0)
        half = 0.2 + np.abs(np.cumsum(rng.normal(0, 0.005, (len(s), 3)), axis=0))
        boxes = np.empty((len(s), 6))
        boxes[:, 0::2], boxes[:, 1::2] = centres - half, centres + half
        path = PathCuboids.from_boxes(s, boxes, 0.0)
        points = rng.uniform(-1.5, 1.5, (50, 3))
        k = int(rng.integers(0, 60))
        u, outside = closest_directions(points, boxes[k])
        T = float(rng.uniform(0.0, 0.4))
        travel = path.travel(u[outside], boxes[k], s[k], np.full((outside.sum(), 1), T))[:, 0]
        now = hull_math.distance_to_cuboid(points[outside], boxes[k])
        last = np.searchsorted(s, s[k] + T - 1e-12)
        for j in range(k, min(last, len(s) - 1) + 1):
            later = hull_math.distance_to_cuboid(points[outside], boxes[j])
            assert np.all(later >= now - travel - 1e-9)


def test_directions_and_bad_input():
    u, outside = closest_directions([[1.0, 0.0, 1.0], [0.2, 0.0, 1.0]], BOX)
    np.testing.assert_allclose(u[0], [1.0, 0.0, 0.0])
    assert outside.tolist() == [True, False] and not u[1].any()
    with pytest.raises(ValueError, match="increasing"):
        PathCuboids.from_boxes(np.array([0.0, 0.0]), np.tile(BOX, (2, 1)), 0.0)
    with pytest.raises(ValueError, match="upper"):
        PathCuboids.from_boxes(np.array([0.0, 1.0]), np.tile(BOX[[1, 0, 3, 2, 5, 4]], (2, 1)), 0.0)
    with pytest.raises(ValueError, match="margin"):
        PathCuboids.from_boxes(np.array([0.0, 1.0]), np.tile(BOX, (2, 1)), -1.0)
    with pytest.raises(ValueError, match="durations"):
        _sliding([1.0, 0, 0]).travel(np.array([[1.0, 0, 0]]), BOX, 0.0, np.array([[-0.1]]))


PARAMETERS = SsmParameters(latency=0.3, stopping_time=0.25, robot_latency=0.06, robot_speed=1.6,
                           intrusion=0.1, human_uncertainty=(0.05, 0.05, 0.05),
                           robot_uncertainty=(0.008, 0.007, 0.011), stopping_distance=0.15)


def _monitor(path, points, s=0.0, **kwargs):
    monitor = SeparationMonitor(PARAMETERS, directed=path, **kwargs)
    context = monitor.CreateDefaultContext()
    frame = PerceptionOutput("test", 0.0, 0.0, PerceptionStatus.OK, tuple(
        BodyPoint(region, np.asarray(p, dtype=float), 2.0, 1.0, 0.0) for region, p in points))
    monitor.GetInputPort("body_points").FixValue(context, frame)
    monitor.GetInputPort("hull").FixValue(context, BOX)
    monitor.GetInputPort("path_state").FixValue(context, [s, 1.0, 0.0, 0.0])
    return monitor, context


def _out(monitor, context, name, region):
    return monitor.GetOutputPort(name).Eval(context)[slot_of(region)]


def test_a_robot_moving_away_needs_less_distance_and_one_moving_closer_the_undirected():
    undirected = PARAMETERS.terms(float("inf"), slot_of(BodyRegion.CHEST))
    chest = (BodyRegion.CHEST, [0.5 + undirected.total - 0.1, 0.0, 1.2])  # 0.1 m inside S_p
    away, context = _monitor(_sliding([-1.0, 0, 0], margin=0.003), [chest])
    assert _out(away, context, "s_r", BodyRegion.CHEST) == pytest.approx(0.003)
    assert _out(away, context, "s_s", BodyRegion.CHEST) == pytest.approx(0.0)
    assert _out(away, context, "protective_distance", BodyRegion.CHEST) == pytest.approx(
        undirected.total - undirected.s_r - undirected.s_s + 0.003)
    assert _out(away, context, "violation", BodyRegion.CHEST) == 0  # it may go on
    toward, context = _monitor(_sliding([2.0, 0, 0]), [chest])  # faster than the bound: capped
    assert _out(toward, context, "s_r", BodyRegion.CHEST) == pytest.approx(undirected.s_r)
    assert _out(toward, context, "s_s", BodyRegion.CHEST) == pytest.approx(undirected.s_s)
    assert _out(toward, context, "violation", BodyRegion.CHEST) == 1
    slow, context = _monitor(_sliding([0.5, 0, 0]), [chest])  # 0.5 m/s: 0.03 m in 0.06 s
    assert _out(slow, context, "s_r", BodyRegion.CHEST) == pytest.approx(0.03)
    assert _out(slow, context, "s_s", BodyRegion.CHEST) == pytest.approx(min(
        0.5 * 0.31, undirected.s_r + undirected.s_s) - 0.03)


def test_the_slot_takes_its_point_with_the_least_margin_and_fails_safe_inside_the_hull():
    # The robot moves towards -y. A hand on its -y side, further away than another on its +x
    # side, is the one with the least margin.
    path = _sliding([0.0, -1.0, 0.0])
    undirected = PARAMETERS.terms(float("inf"), slot_of(BodyRegion.HANDS))
    front = [1.1, 0.0, 1.2]  # 0.6 m in +x: the robot passes by it
    side = [0.25, -0.5 - 0.8, 1.2]  # 0.8 m in -y: the robot comes at it
    monitor, context = _monitor(path, [(BodyRegion.HANDS, front), (BodyRegion.HANDS, side)])
    assert _out(monitor, context, "separation", BodyRegion.HANDS) == pytest.approx(0.8)
    assert _out(monitor, context, "s_r", BodyRegion.HANDS) == pytest.approx(1.0 * 0.06)
    s_p = _out(monitor, context, "protective_distance", BodyRegion.HANDS)
    assert 0.8 - s_p < 0.6 - (undirected.total - undirected.s_r - undirected.s_s)
    inside, context = _monitor(_sliding([-1.0, 0, 0]), [(BodyRegion.HANDS, [0.2, 0.0, 1.0])])
    assert _out(inside, context, "s_r", BodyRegion.HANDS) == pytest.approx(
        PARAMETERS.terms(0.0, slot_of(BodyRegion.HANDS)).s_r)
    assert _out(inside, context, "violation", BodyRegion.HANDS) == 1
    with pytest.raises(ValueError, match="cuboid"):
        SeparationMonitor(PARAMETERS, hull_type="capsules", directed=path)
