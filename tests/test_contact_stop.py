"""The contact study's realistic collision stop (hrsf_drake.collision_stop, ExternalTorqueStop's
filter and latency) and its run log (hrsf_drake.contact_run_log)."""

import json
import math

import pytest

from hrsf_drake.body_regions import BodyRegion as R
from hrsf_drake.collision_stop import CollisionStopConfig, filter_gain
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.contact_run_log import RunLog
from hrsf_drake.contact_study import ContactStudyConfig, RunOutcome, load_contact_study
from hrsf_drake.iso15066 import Contact
from hrsf_drake.systems.external_torque_stop import ExternalTorqueStop


def _stepper(stop):
    context = stop.CreateDefaultContext()
    port = stop.GetInputPort("external_torque")

    def update(t, tau):
        port.FixValue(context, tau)
        context.SetTime(t)
        context.SetDiscreteState(stop.EvalUniquePeriodicDiscreteUpdate(context).value())
        return (stop.GetOutputPort("stop").Eval(context)[0],
                stop.GetOutputPort("detection_time").Eval(context)[0],
                stop.GetOutputPort("stop_time").Eval(context)[0])
    return update


def test_the_defaults_are_the_documented_values():
    config = CollisionStopConfig()
    assert (config.torque_limit, config.filter_time_constant, config.detection_latency,
            config.stop_deceleration) == (20.0, 0.010, 0.010, 3.0)
    assert ContactStudyConfig().collision_stop == config
    # From 100 mm/s: 1 mm during the latency, 1.67 mm braking.
    assert config.overtravel(0.1) == pytest.approx(0.001 + 0.01 / 6.0)
    assert CollisionStopConfig(detection_latency=0, stop_deceleration=0).overtravel(0.5) == 0
    assert filter_gain(0.001, 0.0) == 1.0
    assert filter_gain(0.001, 0.010) == pytest.approx(1 - math.exp(-0.1))
    with pytest.raises(ConfigError, match=r"collision_stop\.filter_time_constant"):
        load_contact_study(scenario_text="{collision_stop: {filter_time_constant: -0.01}}")


def test_a_step_of_torque_is_detected_after_the_filter_and_stops_after_the_latency():
    stop = ExternalTorqueStop(2, 20.0, 0.001, filter_time_constant=0.010, detection_latency=0.005)
    update = _stepper(stop)
    tau = [0.0, -40.0]  # twice the limit: the filter crosses it after T_f ln 2 = 6.9 ms
    detected = None
    for k in range(1, 40):
        stopped, t_detect, t_stop = update(k * 0.001, tau)
        if detected is None and not math.isnan(t_detect):
            detected = k
            assert stopped == 0.0  # not yet: the latency runs
        if stopped:
            break
    assert detected == 7  # 40 (1 - exp(-k/10)) > 20 first at k = 7
    assert t_detect == pytest.approx(0.007)
    assert t_stop == pytest.approx(0.012)  # five 1 ms updates later
    # A short spike below the filter's reach does not stop the robot at all.
    update = _stepper(ExternalTorqueStop(1, 20.0, 0.001, filter_time_constant=0.010))
    assert update(0.001, [60.0])[0] == 0.0  # 60 (1 - e^-0.1) = 5.7 N m
    for k in range(2, 30):
        assert update(k * 0.001, [0.0])[0] == 0.0


def test_without_filter_and_latency_it_is_the_exact_stop():
    update = _stepper(ExternalTorqueStop(1, 20.0, 0.001))
    assert update(0.010, [19.9])[0] == 0.0
    assert update(0.011, [20.1]) == (1.0, 0.011, 0.011)
    with pytest.raises(ValueError, match="detection_latency"):
        ExternalTorqueStop(1, 20.0, 0.001, detection_latency=-1.0)


def _outcome(speed, repeat=0, force=50.0):
    return RunOutcome(region=R.HANDS, contact=Contact.QUASI_STATIC, speed=speed, repeat=repeat,
                      peak_force=force, peak_force_time=0.1, peak_pressure=60.0,
                      peak_pressure_time=0.1, pressure_measured=True, stopped=False,
                      stop_time=math.nan, peak_torque=21.0, contact_time=0.09,
                      approach_speed=speed, time_step=1e-4, reflected_mass=4.5,
                      lateral_offset=0.0, wall_time=1.0)


def test_the_run_log_resumes_and_refuses_another_configuration(tmp_path):
    path = tmp_path / "runs.jsonl"
    config = ContactStudyConfig()
    log = RunLog(path, config)
    log.append(_outcome(0.1))
    log.append(_outcome(0.1, repeat=1))
    with path.open("a") as f:
        f.write('{"region": "hands", "cont')  # the line the stopped sweep was writing
    # Which runs are swept does not matter; what decides a run's result does.
    again = RunLog(path, load_contact_study(scenario_text="{repeats: 1, regions: [hands]}"),
                   resume=True)
    assert len(again) == 2
    back = again.get(_outcome(0.1, repeat=1).key)
    assert back.stop_time != back.stop_time and back.peak_force == 50.0  # NaN survives
    again.append(_outcome(0.2))
    assert len(RunLog(path, config, resume=True)) == 3
    assert all(json.loads(line) for line in path.read_text().splitlines())
    other = load_contact_study(scenario_text="{collision_stop: {detection_latency: 0.02}}")
    with pytest.raises(ValueError, match="collision_stop"):
        RunLog(path, other, resume=True)
    assert len(RunLog(path, other)) == 0  # without resume: a fresh log
