"""The robot's reaction after its collision stop (CollisionReaction, CollisionReactionConfig):
each kind alone, its configuration, and on the contact scenario against the rigid hold."""

import math

import numpy as np
import pytest

from conftest import ROOT
from hrsf_drake import iso15066
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.collision_stop import (
    CollisionReactionConfig, compliant_reference, retract_duration, retract_profile, retract_step)
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.scenario import load_scenario
from hrsf_drake.systems.collision_reaction import CollisionReaction

REFERENCE = [1.0, 2.0, 0.5, 0.5]
REFERENCE_ACCELERATION = [3.0, 4.0]
AT_STOP = [0.9, 1.9, 0.4, 0.4]


def _update(system, context):
    update = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update.get_vector().CopyToVector())


def _stopped(kind, *, t_stop=0.2, torque=(0.0, 0.0), **kwargs):
    """A 2-joint reaction of `kind` that has seen the stop at t_stop with the measured AT_STOP."""
    system = CollisionReaction(2, 0.001, CollisionReactionConfig(kind=kind), **kwargs)
    context = system.CreateDefaultContext()
    system.GetInputPort("desired_state").FixValue(context, REFERENCE)
    system.GetInputPort("desired_acceleration").FixValue(context, REFERENCE_ACCELERATION)
    system.GetInputPort("measured_state").FixValue(context, AT_STOP)
    system.GetInputPort("external_torque").FixValue(context, list(torque))
    system.GetInputPort("stop").FixValue(context, [0.0])
    _update(system, context)
    # Before the stop: the reference passes through.
    np.testing.assert_array_equal(system.GetOutputPort("held_state").Eval(context), REFERENCE)
    np.testing.assert_array_equal(system.GetOutputPort("held_acceleration").Eval(context),
                                  REFERENCE_ACCELERATION)
    assert system.GetOutputPort("stopped").Eval(context)[0] == 0.0
    context.SetTime(t_stop)
    system.GetInputPort("stop").FixValue(context, [1.0])
    _update(system, context)
    assert system.GetOutputPort("stopped").Eval(context)[0] == 1.0
    return system, context


def test_rigid_hold_holds_the_stop_pose():
    system, context = _stopped("rigid_hold", torque=(30.0, 0.0))
    assert system.kind == "rigid_hold"
    system.GetInputPort("measured_state").FixValue(context, [0.0, 0.0, 0.0, 0.0])
    system.GetInputPort("external_torque").FixValue(context, [0.0, 50.0])
    context.SetTime(0.5)
    _update(system, context)  # later measurements do not move the held pose
    np.testing.assert_array_equal(system.GetOutputPort("held_state").Eval(context), [0.9, 1.9, 0, 0])
    np.testing.assert_array_equal(system.GetOutputPort("held_acceleration").Eval(context), [0, 0])


def test_compliant_hold_commands_a_low_stiffness_and_damping_about_the_stop_pose():
    kp, kd = np.array([4000.0, 3000.0]), np.array([126.5, 100.0])
    system, context = _stopped("compliant_hold", kp=kp, kd=kd)
    config = CollisionReactionConfig()
    k_c, d_c = config.compliant_stiffness, config.compliant_damping
    q, v = np.array([0.7, 2.2]), np.array([-0.3, 0.8])  # pushed away from the stop pose
    system.GetInputPort("measured_state").FixValue(context, np.concatenate([q, v]))
    held = system.GetOutputPort("held_state").Eval(context)
    assert held.shape == (4,)
    acceleration = system.GetOutputPort("held_acceleration").Eval(context)
    np.testing.assert_array_equal(acceleration, [0, 0])
    # What the inverse-dynamics controller commands from it: kp (q_d - q) + kd (v_d - v) + a_d.
    commanded = kp * (held[:2] - q) + kd * (held[2:] - v) + acceleration
    np.testing.assert_allclose(commanded, k_c * (np.array([0.9, 1.9]) - q) - d_c * v, rtol=1e-12)
    # The held state follows the measurement (direct feedthrough), not a frozen pose.
    assert not np.allclose(held[:2], [0.9, 1.9])


def test_compliant_reference_reduces_to_the_hold_at_full_gains():
    q, v, q_stop = np.array([0.1]), np.array([0.2]), np.array([0.4])
    q_d, v_d = compliant_reference(q, v, q_stop, np.array([50.0]), np.array([7.0]), 50.0, 7.0)
    np.testing.assert_allclose(q_d, q_stop)
    np.testing.assert_allclose(v_d, [0.0])


def test_retract_moves_along_the_external_torque_by_the_bounded_step_then_holds():
    reach, torque = 1.3, (30.0, -10.0)
    config = CollisionReactionConfig(kind="retract")
    system, context = _stopped("retract", t_stop=0.2, torque=torque, reach=reach)
    step = retract_step(np.array(torque), config.retract_distance, reach)
    # Along tau_ext, |dq|_1 = distance / reach.
    np.testing.assert_allclose(step / np.linalg.norm(step), np.array(torque) / np.linalg.norm(torque))
    assert math.isclose(np.abs(step).sum(), config.retract_distance / reach)
    duration = retract_duration(config.retract_distance, config.retract_speed)
    q_stop = np.array(AT_STOP[:2])
    # Other measurements and torques after the latch change nothing.
    system.GetInputPort("measured_state").FixValue(context, [0.0, 0.0, 0.0, 0.0])
    system.GetInputPort("external_torque").FixValue(context, [0.0, 0.0])
    held = system.GetOutputPort("held_state")
    np.testing.assert_allclose(held.Eval(context), np.concatenate([q_stop, [0, 0]]))
    speeds = []
    for fraction in (0.25, 0.5, 0.75):
        context.SetTime(0.2 + fraction * duration)
        x = held.Eval(context)
        s = 0.5 * (1 - math.cos(math.pi * fraction))
        np.testing.assert_allclose(x[:2], q_stop + s * step, rtol=1e-12)
        speeds.append(np.abs(x[2:]).sum() * reach)  # the bound on any point's speed
        np.testing.assert_allclose(system.GetOutputPort("held_acceleration").Eval(context),
                                   retract_profile(fraction * duration, duration)[2] * step)
    assert max(speeds) <= config.retract_speed * (1 + 1e-9)
    assert max(speeds) > 0.9 * config.retract_speed
    context.SetTime(0.2 + duration + 1.0)  # then a rigid hold of the retracted pose
    np.testing.assert_allclose(held.Eval(context), np.concatenate([q_stop + step, [0, 0]]))
    np.testing.assert_array_equal(system.GetOutputPort("held_acceleration").Eval(context), [0, 0])


def test_retract_with_no_torque_holds_rigidly():
    system, context = _stopped("retract", torque=(0.0, 0.0), reach=1.3)
    context.SetTime(5.0)
    np.testing.assert_array_equal(system.GetOutputPort("held_state").Eval(context), [0.9, 1.9, 0, 0])


def test_the_kinds_need_their_arguments():
    with pytest.raises(ValueError, match="kp and kd"):
        CollisionReaction(2, 0.001, CollisionReactionConfig(kind="compliant_hold"))
    with pytest.raises(ValueError, match="reach"):
        CollisionReaction(2, 0.001, CollisionReactionConfig(kind="retract"))


@pytest.mark.parametrize("text, field", [
    ("{kind: bounce}", "kind"),
    ("{compliant_stiffness: -1}", "compliant_stiffness"),
    ("{compliant_damping: .nan}", "compliant_damping"),
    ("{retract_distance: 0}", "retract_distance"),
    ("{retract_speed: 1.0}", "retract_speed"),
])
def test_config_validation_names_the_field(text, field):
    with pytest.raises(ConfigError, match=rf"safety\.collision_reaction\.{field}"):
        load_scenario(scenario_text="{safety: {collision_reaction: %s}}" % text)


def test_compliant_hold_is_the_default():
    assert load_scenario().safety.collision_reaction == CollisionReactionConfig()
    assert CollisionReactionConfig().kind == "compliant_hold"


# The contact scenario's episode (no_safety, seed 0): the worker's head hits the robot, the stop
# latches, and the worker keeps reaching into the robot.
IMPACT = 0.02  # s after the stop: the impact's force pulse is over (it lasts ~20 ms here)


@pytest.fixture(scope="module")
def contact_runs():
    runs = {}
    for kind in ("rigid_hold", "compliant_hold", "retract"):
        scenario = load_scenario(
            filename=ROOT / "sims" / "scenarios.yaml", scenario_name="contact",
            scenario_text="{simulation: {max_time: 3.0, log_period: 0.001}, "
                          "safety: {collision_reaction: {kind: %s}}}" % kind)
        setup = prepare_study(scenario)
        method = parse_method("no_safety")
        parts = build_hrsf_screwing_diagram(setup, method, 0)
        assert parts.systems["collision_reaction"].kind == kind  # what a report reads
        runs[kind] = simulate_screwing(setup, method, seed=0, parts=parts)
    return runs


def _peak_after(run, delay: float) -> tuple[float, str, float]:
    """The largest region force (N) logged from `delay` s after the stop, its region and time."""
    times, forces = run.logs["contact_force"]
    assert forces.shape == (len(BodyRegion), len(times))
    after = times >= run.collision_stop_time + delay
    masked = np.where(after[None, :], forces, -1.0)
    region, k = np.unravel_index(np.argmax(masked), masked.shape)
    return float(masked[region, k]), list(BodyRegion)[region].value, float(times[k])


def _overall_peak_after_stop(run) -> float:
    """The brief's measure: the largest region force after the stop, or the monitor's overall
    peak where it comes after the stop."""
    logged = _peak_after(run, 0.0)[0]
    overall = [p["peak_force"] for p in run.contact_peaks.values()
               if p["peak_force"] > 0 and p["peak_force_time"] >= run.collision_stop_time]
    return max([logged] + overall)


def test_the_reactions_lower_the_clamping_force_against_the_rigid_hold(contact_runs):
    rigid = contact_runs["rigid_hold"]
    stop = rigid.collision_stop_time
    assert stop is not None
    for kind, run in contact_runs.items():
        assert run.collision_stop_time == stop, kind  # the same contact, the same stop
    rigid_clamp = _peak_after(rigid, IMPACT)[0]
    assert rigid_clamp > 30.0  # the rigid hold does clamp: the stiff controller presses back
    for kind in ("compliant_hold", "retract"):
        run = contact_runs[kind]
        clamp, region, when = _peak_after(run, IMPACT)
        assert clamp < rigid_clamp, (kind, clamp, region, when, rigid_clamp)
        # The impact's peak, 5 ms after the stop, is not raised by the reaction.
        assert _overall_peak_after_stop(run) <= _overall_peak_after_stop(rigid) + 1e-9, kind


def test_the_judge_counts_the_rigid_holds_push_into_the_head_not_the_workers_own(contact_runs):
    skull = BodyRegion.SKULL_FOREHEAD
    limit = iso15066.pressure_limit(skull, iso15066.Contact.QUASI_STATIC)
    (rigid,) = [v for v in contact_runs["rigid_hold"].contact_verdicts if v.violation]
    assert rigid.event.region is skull and rigid.reasons == ("hold_peak",) and rigid.skull
    assert rigid.event.hold_push_peak_pressure > limit  # the robot moved into the head
    assert not rigid.event.robot_began  # the head came at the nearly still robot
    compliant = contact_runs["compliant_hold"].contact_verdicts
    assert not any(v.violation for v in compliant)
    (head,) = [v for v in compliant if v.event.region is skull and
               v.event.onset_time == rigid.event.onset_time]
    # The same impact and hold load, but the yielding robot never pushed: the worker's own.
    assert head.event.hold_peak_pressure > limit and head.event.hold_push_peak_force == 0.0
    assert head.worker_caused and head.event.contact_class == "worker_moving"


# The contact_clamp scenario's episode (no_safety, seed 0): the worker's right hand rests on the
# engine block over screw 1 and the tool comes down onto it: a hand pinned against the cell (about
# 100 s each: the resting hand's hydroelastic contact is the slow part of the simulation).
@pytest.fixture(scope="module")
def clamp_runs():
    runs = {}
    for kind in ("rigid_hold", "compliant_hold"):
        scenario = load_scenario(
            filename=ROOT / "sims" / "scenarios.yaml", scenario_name="contact_clamp",
            scenario_text="{safety: {collision_reaction: {kind: %s}}}" % kind)
        runs[kind] = simulate_screwing(prepare_study(scenario), parse_method("no_safety"), seed=0)
    return runs


def test_a_rigid_hold_keeps_a_pinned_hand_pinned_and_the_compliant_hold_lets_it_go(clamp_runs):
    pinned = {}
    for kind, run in clamp_runs.items():
        assert run.collision_stop_time is not None, kind
        (verdict,) = [v for v in run.contact_verdicts if v.event.contact_class == "clamped_cell"]
        assert verdict.event.region is BodyRegion.HANDS and verdict.event.robot_began
        assert not verdict.violation, (kind, verdict.reasons)  # within Table A.2's hand limits
        pinned[kind] = verdict
    rigid_run = clamp_runs["rigid_hold"]
    stop_to_end = rigid_run.simulated_time - rigid_run.collision_stop_time
    assert pinned["rigid_hold"].unreleased
    # From the monitor's first update after the stop latched (its period: the plant's step).
    assert pinned["rigid_hold"].pinned_after_stop == pytest.approx(stop_to_end, abs=2e-3)
    assert not pinned["compliant_hold"].unreleased
    assert pinned["compliant_hold"].pinned_after_stop < stop_to_end
    # The same contact: the same onset and peak before either reaction acts.
    rigid, compliant = (pinned[k].event for k in ("rigid_hold", "compliant_hold"))
    assert compliant.onset_time == rigid.onset_time
    assert compliant.peak_force == pytest.approx(rigid.peak_force, rel=0.02)
