"""The TCP line path and its time law (hrsf_drake.line_path), StoppablePathMotion and
ExternalTorqueStop (systems/)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hrsf_drake import cell_model, line_path
from hrsf_drake.line_path import TrapezoidProfile, braking
from hrsf_drake.screwing_path import PathPlanningError
from hrsf_drake.systems.stoppable_path_motion import StoppablePathMotion
from hrsf_drake.systems.external_torque_stop import ExternalTorqueStop

GUESS = [-0.98, 0.80, 0.97, -1.31, -0.65, 1.36, 0.0]
P_START = np.array([0.55, -0.25, 1.0])
DOWN = np.array([0.0, 0.0, -1.0])


@pytest.fixture(scope="module")
def plant():
    plant, _ = cell_model.make_control_plant()
    return plant


@pytest.fixture(scope="module")
def path(plant):
    return line_path.plan_line_path(plant, p_start=P_START, direction=DOWN, length=0.1,
                                    q_guess=GUESS)


@given(s0=st.floats(-1, 1), length=st.floats(1e-3, 1), speed=st.floats(0.01, 2),
       acceleration=st.floats(0.1, 20))
@settings(max_examples=200, deadline=None)
def test_trapezoid_profile_reaches_its_end_within_its_limits(s0, length, speed, acceleration):
    p = TrapezoidProfile(s0, s0 + length, speed, acceleration)
    assert p.peak_speed <= speed + 1e-12
    times = np.linspace(-0.1, p.duration + 0.1, 401)
    samples = np.array([p.at(t) for t in times])
    assert samples[0, 0] == s0 and samples[-1, 0] == s0 + length
    assert np.all(samples[:, 1] >= -1e-12) and np.all(samples[:, 1] <= p.peak_speed + 1e-12)
    assert np.all(np.abs(samples[:, 2]) <= acceleration + 1e-12)
    assert np.all(np.diff(samples[:, 0]) >= -1e-12)  # never goes back
    # Position is the integral of speed (trapezoid rule on a fine grid).
    integral = s0 + np.concatenate([[0], np.cumsum(np.diff(times) * (samples[1:, 1]
                                                                     + samples[:-1, 1]) / 2)])
    dt = times[1] - times[0]
    np.testing.assert_allclose(samples[:, 0], integral, atol=acceleration * dt ** 2 + 1e-9)
    s_mid = s0 + 0.3 * length
    assert p.at(p.time_at(s_mid))[0] == pytest.approx(s_mid, abs=1e-9)


def test_braking():
    assert braking(0.2, 0.3, 0.0, 0.5) == (0.2, 0.0, 0.0)  # hold at once
    s, v, a = braking(0.2, 0.3, 3.0, 0.05)
    assert (s, v, a) == pytest.approx((0.2 + 0.3 * 0.05 - 1.5 * 0.05 ** 2, 0.15, -3.0))
    assert braking(0.2, 0.3, 3.0, 1.0) == pytest.approx((0.2 + 0.3 ** 2 / 6, 0.0, 0.0))


def test_line_path_keeps_the_tcp_on_the_line_at_the_commanded_speed(plant, path):
    context = plant.CreateDefaultContext()
    tcp = plant.GetFrameByName(cell_model.TCP_FRAME)
    for s in np.linspace(0, path.length, 47):
        plant.SetPositions(context, path.q(s))
        X_WT = tcp.CalcPoseInWorld(context)
        np.testing.assert_allclose(X_WT.translation(), path.point(s), atol=2e-5)
        assert X_WT.rotation().col(2) @ DOWN > math.cos(1e-4)
        # TCP speed per unit path speed: |J q'(s)| = 1, along the line.
        v = line_path.tcp_jacobian(plant, context) @ path.dq_ds(s)
        assert np.linalg.norm(v) == pytest.approx(1.0, abs=0.005)
        assert v @ DOWN == pytest.approx(np.linalg.norm(v), rel=1e-4)
    assert path.s_of_point(P_START + 0.04 * DOWN) == pytest.approx(0.04)


def test_reflected_mass_is_the_plants(plant, path):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, path.q(0.05))
    m = line_path.reflected_mass(plant, context, DOWN)
    # Below the ISO simplification M/2 + m_L = 8.6 kg in this pose, and symmetric in direction.
    assert 2.0 < m < 8.6
    assert line_path.reflected_mass(plant, context, -DOWN) == pytest.approx(m)


def test_unreachable_line_fails(plant):
    with pytest.raises(PathPlanningError):
        line_path.plan_line_path(plant, p_start=[3.0, 0, 1.0], direction=DOWN, length=0.05,
                                 q_guess=GUESS)


def test_path_motion_follows_the_profile_and_stops(path):
    profile = TrapezoidProfile(0.0, 0.08, 0.2, 2.0)
    motion = StoppablePathMotion(path, profile, period=0.001)
    context = motion.CreateDefaultContext()
    stop = motion.GetInputPort("stop")
    stop.FixValue(context, [0.0])
    t = profile.ramp_time + 0.05
    context.SetTime(t)
    s, s_dot, _ = profile.at(t)
    xd = motion.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(xd[:7], path.q(s))
    np.testing.assert_allclose(xd[7:], path.dq_ds(s) * s_dot)
    np.testing.assert_allclose(motion.GetOutputPort("desired_acceleration").Eval(context),
                               path.d2q_ds2(s) * s_dot ** 2)
    # No stop requested: the update changes nothing.
    context.SetDiscreteState(motion.EvalUniquePeriodicDiscreteUpdate(context).value())
    assert motion.GetOutputPort("path_state").Eval(context)[2] == 0.0
    # The stop latches at the reference of that moment and holds it from then on.
    stop.FixValue(context, [1.0])
    context.SetDiscreteState(motion.EvalUniquePeriodicDiscreteUpdate(context).value())
    stop.FixValue(context, [0.0])
    context.SetTime(t + 0.3)
    xd = motion.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(xd[:7], path.q(s))
    np.testing.assert_array_equal(xd[7:], 0.0)
    np.testing.assert_allclose(motion.GetOutputPort("path_state").Eval(context), [s, 0, 1, t])


def test_path_motion_brakes_at_the_configured_deceleration(path):
    profile = TrapezoidProfile(0.0, 0.08, 0.2, 2.0)
    motion = StoppablePathMotion(path, profile, period=0.001, stop_deceleration=5.0)
    context = motion.CreateDefaultContext()
    t = profile.ramp_time + 0.02
    context.SetTime(t)
    motion.GetInputPort("stop").FixValue(context, [1.0])
    context.SetDiscreteState(motion.EvalUniquePeriodicDiscreteUpdate(context).value())
    context.SetTime(t + 0.02)
    s, s_dot, stopped, t_stop = motion.GetOutputPort("path_state").Eval(context)
    assert (stopped, t_stop) == (1.0, t)
    assert s_dot == pytest.approx(0.2 - 5.0 * 0.02)
    with pytest.raises(ValueError, match="leaves the path"):
        StoppablePathMotion(path, TrapezoidProfile(0.0, 1.0, 0.2, 2.0), period=0.001)


def test_torque_stop_latches_above_the_limit():
    stop = ExternalTorqueStop(7, 20.0, 0.001)
    context = stop.CreateDefaultContext()
    port = stop.GetInputPort("external_torque")

    def update(t, tau):
        port.FixValue(context, tau)
        context.SetTime(t)
        context.SetDiscreteState(stop.EvalUniquePeriodicDiscreteUpdate(context).value())

    update(0.010, [0, 19.9, -19.9, 0, 0, 0, 0])
    assert stop.GetOutputPort("stop").Eval(context)[0] == 0.0
    assert math.isnan(stop.GetOutputPort("stop_time").Eval(context)[0])
    update(0.011, [0, 0, 0, 0, 0, -20.5, 0])  # a negative torque counts too
    assert stop.GetOutputPort("stop").Eval(context)[0] == 1.0
    assert stop.GetOutputPort("stop_time").Eval(context)[0] == 0.011
    update(0.012, np.zeros(7))  # it stays latched
    assert stop.GetOutputPort("stop").Eval(context)[0] == 1.0
    assert stop.GetOutputPort("stop_time").Eval(context)[0] == 0.011
    np.testing.assert_allclose(stop.GetOutputPort("peak_torque").Eval(context),
                               [0, 19.9, 19.9, 0, 0, 20.5, 0])
    with pytest.raises(ValueError):
        ExternalTorqueStop(7, 0.0, 0.001)
