"""The worker's scripted motion: seeded, within the joint limits, through the paper's three phases."""

import math

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from hrsf_drake.human_motion import (
    COEXISTENCE, COLLABORATION, COOPERATION, JOINTS, make_human_script)
from hrsf_drake.mannequin import add_mannequin, pose_vector
from hrsf_drake.scenario import HumanConfig
from hrsf_drake.systems.human_motion import HumanMotion, mannequin_position_order

CONFIG = HumanConfig()


@pytest.fixture(scope="module")
def plant():
    plant = MultibodyPlant(0.0)
    instance = add_mannequin(plant)
    plant.Finalize()
    return plant, instance


def test_a_seed_repeats_the_script_exactly_and_another_differs():
    a = make_human_script(CONFIG, 7, duration=40)
    b = make_human_script(CONFIG, 7, duration=40)
    c = make_human_script(CONFIG, 8, duration=40)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.collaboration_start == b.collaboration_start
    n = min(len(a.times), len(c.times))
    assert not np.allclose(a.positions[:n], c.positions[:n])


@pytest.mark.parametrize("seed", range(6))
def test_phases_positions_and_speed(seed):
    script = make_human_script(CONFIG, seed, duration=60)
    assert list(np.unique(script.phases)) == [COEXISTENCE, COLLABORATION, COOPERATION]
    assert np.all(np.diff(script.phases) >= 0)
    x, y = script.joint("base_x"), script.joint("base_y")
    start, work = np.array(CONFIG.start), np.array(CONFIG.work_spot)
    assert np.all(np.abs([x[0], y[0]] - start) <= CONFIG.start_jitter + 1e-9)
    collab = script.phases == COLLABORATION
    assert np.all(np.abs(x[collab] - work[0]) <= CONFIG.work_jitter + 1e-9)
    coop_end = np.array([x[-1], y[-1]])
    assert np.all(np.abs(coop_end - CONFIG.cooperation_spot) <= CONFIG.cooperation_jitter + 1e-9)
    # Walking speed within the configured range.
    speed = np.hypot(np.diff(x), np.diff(y)) / np.diff(script.times)
    assert speed.max() <= CONFIG.walking_speed[1] + 1e-6
    assert speed.max() >= CONFIG.walking_speed[0] - 1e-6
    # At the block the worker faces the robot (-x).
    yaw = script.joint("base_yaw")[collab]
    assert np.all(np.abs(np.cos(yaw) + 1) < 1e-6)
    duration = script.cooperation_start - script.collaboration_start
    assert CONFIG.collaboration_time[0] <= duration <= CONFIG.collaboration_time[1] + 3.0


def test_every_joint_stays_within_its_limits(plant):
    plant, instance = plant
    order = mannequin_position_order(plant, instance)
    lower = plant.GetPositionLowerLimits()
    upper = plant.GetPositionUpperLimits()
    for seed in range(10):
        script = make_human_script(HumanConfig(sitting_probability=0.5), seed, duration=60)
        q = script.positions[:, order]
        assert np.all(q >= lower - 1e-9) and np.all(q <= upper + 1e-9), seed


def test_sitting_lowers_the_pelvis_at_the_block():
    script = make_human_script(HumanConfig(sitting_probability=1.0), 0, duration=40)
    assert script.sitting
    collab = script.phases == COLLABORATION
    assert script.joint("pelvis_height")[collab].min() == pytest.approx(-0.42)
    assert script.joint("hip_left_flexion")[collab].max() == pytest.approx(math.pi / 2)
    standing = make_human_script(HumanConfig(sitting_probability=0.0), 0, duration=40)
    assert not standing.sitting and np.all(standing.joint("pelvis_height") == 0)


def test_system_outputs_the_script_in_the_plants_order(plant):
    plant, instance = plant
    script = make_human_script(CONFIG, 2, duration=30)
    system = HumanMotion(make_human_script(CONFIG, 5, duration=30),
                         mannequin_position_order(plant, instance), period=0.02)
    context = system.CreateDefaultContext()
    system.set_script(context, script)
    assert system.script(context) is script
    t = 6.0
    context.SetTime(t)
    update = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update.get_vector().CopyToVector())
    q = system.GetOutputPort("human_position").Eval(context)
    values, _ = script.sample(t)
    expected = pose_vector(plant, instance, **{n: float(v) for n, v in zip(JOINTS, values)})
    np.testing.assert_allclose(q, expected, atol=1e-12)
    assert system.GetOutputPort("phase").Eval(context)[0] == script.phase_at(t)
    state = system.GetOutputPort("human_state").Eval(context)
    np.testing.assert_allclose(state[:len(q)], q)
