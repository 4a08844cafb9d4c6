"""ProtectiveHull, SeparationMonitor and VelocityLimiter with fixed inputs, and the fail-safe paths."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.geometry import Role
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, ZeroOrderHold

from hrsf_drake import hull as hull_math
from hrsf_drake import ssm
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.body_slots import FAIL_SAFE, NO_LIMIT, NUM_SLOTS, WHOLE_BODY, slot_of
from hrsf_drake.cell_model import make_robot_model
from hrsf_drake.perception.types import BodyPoint, PerceptionOutput, PerceptionStatus
from hrsf_drake.robot_geometry import robot_bounding_spheres
from hrsf_drake.scene_geometry import body_geometries
from hrsf_drake.speed_presets import paper_preset
from hrsf_drake.surface_points import surface_points
from hrsf_drake.presence import rectangle_area
from hrsf_drake.systems.presence_tracker import PresenceTracker
from hrsf_drake.systems.protective_hull import ProtectiveHull
from hrsf_drake.systems.separation_monitor import SeparationMonitor, SsmParameters
from hrsf_drake.systems.velocity_limiter import FailSafe, VelocityLimiter

HOME = np.array([-0.8, 0.3, 0.0, -1.4, 0.0, 1.4, 0.0])
PARAMETERS = SsmParameters(latency=0.812, stopping_time=0.0, robot_latency=0.003,
                           robot_speed=1.6, intrusion=0.0,
                           human_uncertainty=(0.087, 0.071, 0.151),
                           robot_uncertainty=(0.008, 0.007, 0.011))


@pytest.fixture(scope="module")
def robot():
    model = make_robot_model()
    spheres = robot_bounding_spheres(model.plant, model.scene_graph.model_inspector(),
                                     model.model.robot)
    return model, spheres


def _robot_surface(model, q):
    """Points on every robot proximity geometry at q, in W."""
    plant, inspector = model.plant, model.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, model.model.robot, q)
    points = []
    for body_index, geometry_ids in body_geometries(plant, inspector, model.model.robot,
                                                    Role.kProximity):
        X_WB = plant.EvalBodyPoseInWorld(context, plant.get_body(body_index))
        for g in geometry_ids:
            X_WG = X_WB.multiply(inspector.GetPoseInFrame(g))
            points.append(X_WG.multiply(surface_points(inspector.GetShape(g), 0.01).T).T)
    return np.vstack(points)


@pytest.mark.parametrize("q", [HOME, np.zeros(7), np.array([0.5, 1.0, -0.5, -1.5, 0.7, 1.8, 2.0])])
def test_hull_encloses_every_robot_surface_point(robot, q):
    model, spheres = robot
    hull = ProtectiveHull(model, spheres, margin=0.02)
    context = hull.CreateDefaultContext()
    hull.get_input_port().FixValue(context, q)
    cuboid = hull.GetOutputPort("hull").Eval(context)
    surface = _robot_surface(model, q)
    assert np.all(hull_math.distance_to_cuboid(surface, cuboid) == 0)
    # Tight: the surface touches each face within the margin and the sphere slack.
    lower, upper = surface.min(axis=0), surface.max(axis=0)
    np.testing.assert_allclose(cuboid[0::2], lower - 0.02, atol=0.03)
    np.testing.assert_allclose(cuboid[1::2], upper + 0.02, atol=0.03)
    p_A, p_B, radii = hull.GetOutputPort("capsules").Eval(context)
    assert len(radii) == len(spheres.body_indices)
    assert np.all(hull_math.distance_to_capsules(surface, p_A, p_B, radii) == 0)


def test_hull_follows_q_through_its_cache(robot):
    model, spheres = robot
    hull = ProtectiveHull(model, spheres)
    context = hull.CreateDefaultContext()
    hull.get_input_port().FixValue(context, np.zeros(7))
    upright = hull.GetOutputPort("hull").Eval(context).copy()
    hull.get_input_port().FixValue(context, HOME)
    assert not np.allclose(hull.GetOutputPort("hull").Eval(context), upright)
    assert upright[5] == pytest.approx(0.8 + 1.266 + 0.21, abs=0.01)  # tool tip, straight up


def _frame(points, capture_time=0.0, status=PerceptionStatus.OK):
    return PerceptionOutput("test", capture_time, capture_time, status, tuple(points))


def _point(region, p, depth=2.5, t=0.0):
    return BodyPoint(region, np.asarray(p, dtype=float), depth, 1.0, t)


HULL = np.array([0.0, 0.5, -0.5, 0.5, 0.8, 1.5])


def _monitor(frame, hull=HULL):
    monitor = SeparationMonitor(PARAMETERS)
    context = monitor.CreateDefaultContext()
    monitor.GetInputPort("body_points").FixValue(context, frame)
    monitor.GetInputPort("hull").FixValue(context, hull)
    return monitor, context


def test_separation_and_all_six_terms_per_slot():
    frame = _frame([_point(BodyRegion.HANDS, [0.9, 0.0, 1.0]),
                    _point(BodyRegion.HANDS, [0.8, 0.0, 1.0]),
                    _point(BodyRegion.SKULL_FOREHEAD, [2.5, 0.0, 1.7])])
    monitor, context = _monitor(frame)
    d = monitor.GetOutputPort("separation").Eval(context)
    hands, skull = slot_of(BodyRegion.HANDS), slot_of(BodyRegion.SKULL_FOREHEAD)
    assert d[hands] == pytest.approx(0.3)  # the nearer of the two hand points
    assert d[skull] == pytest.approx(math.hypot(2.0, 0.2))
    assert d[slot_of(BodyRegion.CHEST)] == math.inf
    near = ssm.protective_distance(latency=0.812, robot_latency=0.003, robot_speed=1.6,
                                   human_uncertainty=(0.087, 0.071, 0.151),
                                   robot_uncertainty=(0.008, 0.007, 0.011), separation=0.3)
    far = ssm.protective_distance(latency=0.812, robot_latency=0.003, robot_speed=1.6,
                                  human_uncertainty=(0.087, 0.071, 0.151),
                                  robot_uncertainty=(0.008, 0.007, 0.011))
    s_p = monitor.GetOutputPort("protective_distance").Eval(context)
    assert s_p[hands] == pytest.approx(near.total)  # 2.0 m/s within 0.5 m
    assert s_p[skull] == pytest.approx(far.total)
    for term in ssm.TERM_NAMES:
        values = monitor.GetOutputPort(term).Eval(context)
        assert values[skull] == pytest.approx(getattr(far, term))
    assert monitor.GetOutputPort("s_h").Eval(context)[skull] == pytest.approx(1.6 * 0.812)
    violation = monitor.GetOutputPort("violation").Eval(context)
    assert violation[hands] == 1 and violation[skull] == 0
    assert violation[slot_of(BodyRegion.CHEST)] == 0
    assert monitor.GetOutputPort("min_separation").Eval(context)[0] == pytest.approx(0.3)


def test_capsule_hull_is_tighter():
    frame = _frame([_point(None, [0.6, 0.45, 1.45])])
    cuboid = SeparationMonitor(PARAMETERS, hull_type="cuboid")
    capsule = SeparationMonitor(PARAMETERS, hull_type="capsules")
    results = []
    for monitor in (cuboid, capsule):
        context = monitor.CreateDefaultContext()
        monitor.GetInputPort("body_points").FixValue(context, frame)
        monitor.GetInputPort("hull").FixValue(context, HULL)
        monitor.GetInputPort("capsules").FixValue(
            context, (np.array([[0.1, 0.0, 0.9]]), np.array([[0.1, 0.0, 1.4]]), np.array([0.1])))
        results.append(monitor.GetOutputPort("separation").Eval(context)[WHOLE_BODY])
    assert results[0] == pytest.approx(0.1)
    assert results[1] == pytest.approx(np.linalg.norm([0.5, 0.45, 0.05]) - 0.1)
    with pytest.raises(ValueError, match="hull_type"):
        SeparationMonitor(PARAMETERS, hull_type="sphere")


def test_untrusted_frames_give_nan_and_violations():
    monitor, context = _monitor(_frame([_point(None, [np.nan, 0, 1])]))
    assert np.all(np.isnan(monitor.GetOutputPort("separation").Eval(context)))
    assert np.all(monitor.GetOutputPort("violation").Eval(context) == 1)
    # A tracked person out of sight (the PresenceTracker's PERSON_LOST) is untrusted too.
    monitor, context = _monitor(_frame([], status=PerceptionStatus.PERSON_LOST))
    assert np.all(np.isnan(monitor.GetOutputPort("separation").Eval(context)))
    assert np.all(monitor.GetOutputPort("violation").Eval(context) == 1)
    # NO_PERSON reaches the monitor only where the PresenceTracker accepts "nobody there" (seen
    # leaving, or never seen): then there is nothing to violate.
    monitor, context = _monitor(_frame([], status=PerceptionStatus.NO_PERSON))
    assert np.all(monitor.GetOutputPort("violation").Eval(context) == 0)


PRESET = paper_preset()


def _limiter_context(frame, violation, t=0.1, max_age=0.5):
    limiter = VelocityLimiter(PRESET, full_speed=1.6, max_age=max_age)
    context = limiter.CreateDefaultContext()
    context.SetTime(t)
    limiter.GetInputPort("body_points").FixValue(context, frame)
    limiter.GetInputPort("violation").FixValue(context, violation)
    return limiter, context


def _decide(frame, violation, **kw):
    limiter, context = _limiter_context(frame, violation, **kw)
    return limiter.decide(context)


OK_FRAME = _frame([_point(BodyRegion.HANDS, [1, 0, 1])])


def test_cap_is_full_speed_or_the_smallest_violating_region():
    none = np.zeros(NUM_SLOTS)
    assert _decide(OK_FRAME, none) == (1.6, NO_LIMIT, FailSafe.NONE)
    violation = none.copy()
    violation[slot_of(BodyRegion.THIGHS)] = violation[slot_of(BodyRegion.HANDS)] = 1
    cap, slot, code = _decide(OK_FRAME, violation)
    assert cap == pytest.approx(0.1) and slot == slot_of(BodyRegion.HANDS)
    violation[WHOLE_BODY] = 1
    cap, slot, _ = _decide(OK_FRAME, violation)
    assert cap == pytest.approx(PRESET.most_restrictive) and slot == WHOLE_BODY


@pytest.mark.parametrize("frame, t, code", [
    (None, 0.1, FailSafe.NO_OUTPUT),
    (OK_FRAME, 0.6, FailSafe.STALE),  # older than max_age = 0.5 s
    (_frame([_point(None, [1, 0, 1], depth=np.nan)]), 0.1, FailSafe.INVALID),
    (_frame([_point(None, [1, 0, 1], depth=0.3)]), 0.1, FailSafe.INVALID),
    (_frame([_point(None, [1, 0, 1], depth=8.5)]), 0.1, FailSafe.INVALID),
    (_frame([], status=PerceptionStatus.FAILED), 0.1, FailSafe.INVALID),
    (_frame([], status=PerceptionStatus.PERSON_LOST), 0.1, FailSafe.PERSON_LOST),
    (_frame([], status=PerceptionStatus.PERSON_LOST), 0.6, FailSafe.STALE),
])
def test_each_failure_gives_the_most_restrictive_cap(frame, t, code):
    cap, slot, why = _decide(frame, np.zeros(NUM_SLOTS), t=t)
    assert (cap, slot, why) == (PRESET.most_restrictive, FAIL_SAFE, code)


def test_a_nan_violation_flag_fails_safe():
    violation = np.zeros(NUM_SLOTS)
    violation[2] = np.nan
    assert _decide(OK_FRAME, violation)[2] is FailSafe.INVALID


class _FaultySource(LeafSystem):
    """Body points that are valid until `t_fail`, then fail in the way named by `fault`."""

    def __init__(self, fault: str, t_fail: float):
        super().__init__()
        self._fault, self._t_fail = fault, t_fail
        self.DeclareAbstractOutputPort("body_points", lambda: AbstractValue.Make(None), self._calc,
                                       prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        t = context.get_time()
        point = _point(BodyRegion.THIGHS, [3, 0, 1], t=t)
        if t < self._t_fail:
            output.set_value(_frame([point], capture_time=t))
        elif self._fault == "none":
            output.set_value(None)
        elif self._fault == "stale":
            output.set_value(_frame([_point(BodyRegion.THIGHS, [3, 0, 1], t=0.0)], 0.0))
        elif self._fault == "nan":
            output.set_value(_frame([_point(BodyRegion.THIGHS, [3, 0, 1], np.nan, t=t)], t))
        elif self._fault == "range":
            output.set_value(_frame([_point(BodyRegion.THIGHS, [3, 0, 1], 0.2, t=t)], t))
        elif self._fault == "failed":
            output.set_value(_frame([], t, PerceptionStatus.FAILED))
        elif self._fault == "nobody":  # the tracked worker vanishes in the middle of the cell
            output.set_value(_frame([], t, PerceptionStatus.NO_PERSON))
        elif self._fault == "exception":
            raise RuntimeError("perception crashed")


@pytest.mark.parametrize("fault", ["none", "stale", "nan", "range", "failed", "exception",
                                   "nobody"])
def test_fail_safe_within_one_control_period_in_a_diagram(fault):
    """The cap, sampled by the safety PLC every control period, is the most restrictive at the
    first sample after the failure begins (`stale`: after the frame outgrows its budget), with the
    PresenceTracker between the perception and the limiter as in the study's Diagram."""
    period, t_fail, budget = 0.004, 0.1, 0.05
    builder = DiagramBuilder()
    source = builder.AddSystem(_FaultySource(fault, t_fail))
    tracker = builder.AddSystem(PresenceTracker(rectangle_area(-5, 5, -5, 5), exit_margin=0.5,
                                                period=period))
    limiter = builder.AddSystem(VelocityLimiter(PRESET, full_speed=1.6, max_age=budget))
    no_violation = builder.AddSystem(ConstantVectorSource(np.zeros(NUM_SLOTS)))
    builder.Connect(source.get_output_port(), tracker.get_input_port())
    builder.Connect(tracker.GetOutputPort("body_points"), limiter.GetInputPort("body_points"))
    builder.Connect(no_violation.get_output_port(), limiter.GetInputPort("violation"))
    plc = builder.AddSystem(ZeroOrderHold(period, 1))
    builder.Connect(limiter.GetOutputPort("speed_cap"), plc.get_input_port())
    log = LogVectorOutput(plc.get_output_port(), builder, period)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.3)
    record = log.FindLog(simulator.get_context())
    t, cap = record.sample_times(), record.data()[0]
    assert np.all(cap[(t > period) & (t < t_fail)] == 1.6)
    onset = t_fail + (budget if fault == "stale" else 0.0)
    after = t >= onset + period + 1e-9
    assert np.all(cap[after] == PRESET.most_restrictive)


def test_per_slot_terms_reach_their_ports():
    """T_s, S_s and Z_d per slot (SsmParameters from ssm_terms): each slot's ports carry its own."""
    z_d = tuple(0.1 + 0.01 * i for i in range(NUM_SLOTS))
    t_s = tuple(0.1 + 0.005 * i for i in range(NUM_SLOTS))
    s_s = tuple(0.05 + 0.002 * i for i in range(NUM_SLOTS))
    parameters = SsmParameters(latency=0.3, stopping_time=t_s, robot_latency=0.059,
                               robot_speed=1.6, intrusion=0.114, human_uncertainty=z_d,
                               robot_uncertainty=(0.008, 0.007, 0.011), stopping_distance=s_s)
    monitor = SeparationMonitor(parameters)
    context = monitor.CreateDefaultContext()
    monitor.GetInputPort("body_points").FixValue(context, _frame(
        [_point(BodyRegion.HANDS, [3.0, 0.0, 1.0])]))
    monitor.GetInputPort("hull").FixValue(context, HULL)
    hands = slot_of(BodyRegion.HANDS)
    ports = {name: monitor.GetOutputPort(name).Eval(context) for name in ssm.TERM_NAMES}
    assert ports["s_h"][hands] == pytest.approx(1.6 * (0.3 + t_s[hands]))
    assert ports["s_r"][hands] == pytest.approx(1.6 * 0.059)
    assert ports["s_s"][hands] == pytest.approx(s_s[hands])
    assert ports["z_d"][hands] == pytest.approx(z_d[hands])
    assert ports["c"][hands] == pytest.approx(0.114)
    assert ports["z_d"][WHOLE_BODY] == pytest.approx(z_d[WHOLE_BODY])
    assert parameters.terms(math.inf).total == pytest.approx(max(
        parameters.terms(math.inf, i).total for i in range(NUM_SLOTS)))
    with pytest.raises(ValueError, match="stopping_time"):
        SsmParameters(latency=0.3, stopping_time=(0.1, 0.2), robot_latency=0.0, robot_speed=1.6,
                      intrusion=0.0, human_uncertainty=(0, 0, 0), robot_uncertainty=(0, 0, 0))
