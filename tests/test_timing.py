"""The latency chain (hrsf_drake.timing): every resolved time by hand, and bad input refused."""

import math

import pytest

from hrsf_drake import timing


def test_robot_reaction_time_is_the_whole_chain():
    # T_r 3 ms + PLC sample 4 ms + t_Adj 50 ms + scaler 2 ms = 59 ms; 94 mm at 1.6 m/s.
    t = timing.robot_reaction_time(robot_state_latency=0.003, plc_delay=0.05,
                                   control_period=0.004, scaler_period=0.002)
    assert t == pytest.approx(0.059)
    assert 1.6 * t == pytest.approx(0.0944)
    with pytest.raises(ValueError, match="plc_delay"):
        timing.robot_reaction_time(robot_state_latency=0.003, plc_delay=-1,
                                   control_period=0.004, scaler_period=0.002)


def test_a_camera_chain_ages_its_frames_and_adds_the_plc_and_a_period():
    # Sensing 0.2 s, control period 4 ms, t_Adj 50 ms: budget 0.204 s, T_lat 0.258 s.
    t = timing.perception_timing(0.2, plc_delay=0.05, control_period=0.004, stopping_time=0.19)
    assert t.staleness_budget == pytest.approx(0.204)
    assert t.reaction_latency == pytest.approx(0.258)
    assert t.reaction_time == pytest.approx(0.448)


def test_a_sensor_without_aged_output_has_no_staleness_budget():
    scanner = timing.sensor_timing(0.06, plc_delay=0.05, control_period=0.004, stopping_time=0.2)
    assert scanner.staleness_budget is None
    assert scanner.reaction_latency == pytest.approx(0.114)
    none = timing.sensor_timing(0.0, plc_delay=0.05, control_period=0.004, stopping_time=0.2)
    assert none.reaction_latency == pytest.approx(0.054) and none.sensing_latency == 0.0


def test_the_oracle_splits_t_lat_max_into_two_frame_latencies():
    # t_Lat-Max 0.6 s with t_Adj 0.05 s: P = 0.275 s; never negative.
    assert timing.oracle_processing_time(0.6, 0.05) == pytest.approx(0.275)
    assert timing.oracle_processing_time(0.03, 0.05) == 0.0
    # A network: its t_Lat-Max without t_Adj, at least a frame.
    assert timing.network_sensing(0.5, plc_delay=0.05, frame_period=1 / 30) == pytest.approx(0.45)
    assert timing.network_sensing(0.05, plc_delay=0.05, frame_period=1 / 30) == pytest.approx(1 / 30)


def test_the_declared_reaction_is_the_data_sheets_not_the_chain():
    # Sensor 0.3 s declared + 2 x 4 ms PLC cycles + braking 1 / (5/s^2) = 0.2 s: 0.508 s.
    assert timing.declared_reaction(0.3, control_period=0.004,
                                    max_path_acceleration=5.0) == pytest.approx(0.508)
    assert timing.braking_time(4.0) == pytest.approx(0.25)
    assert timing.machine_stopping_time(plc_delay=0.05, control_period=0.004,
                                        stopping_time=0.2) == pytest.approx(0.254)
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="max_path_acceleration"):
            timing.braking_time(bad)


@pytest.mark.parametrize("field", ["sensing_latency", "reaction_latency", "stopping_time",
                                   "staleness_budget"])
def test_a_timing_refuses_negative_or_infinite_times(field):
    values = dict(sensing_latency=0.1, staleness_budget=0.2, reaction_latency=0.3,
                  stopping_time=0.2)
    for bad in (-0.1, math.inf, math.nan):
        with pytest.raises(ValueError, match=field):
            timing.Timing(**{**values, field: bad})
