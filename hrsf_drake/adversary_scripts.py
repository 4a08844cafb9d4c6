"""The open-loop adversarial workers as scripts (`AdversaryConfig` kinds `approach` and
`leave_return`), made with the keyframe and gait machinery of `human_motion.py`.

The result is a `human_motion.HumanScript` like the three-phase worker's, so `HumanMotion` plays it:
the phase is coexistence while the worker walks in and collaboration from its arrival at the target.
A worker faces `FACE` (the middle of the robot's table) at its target. The thrust's duration is
chosen so that the fingertip's peak speed is `hand_speed`: a smoothstep over T of a straight arm's
flexion by dtheta peaks at 1.5 dtheta / T rad/s, so T = 1.5 dtheta L / hand_speed with L the arm's
length from the shoulder to the fingertip. `rest_hand` raises the right arm at the side, moves
the hand 10 cm above `hand_point` and lays it there, back up (the postures from
`hand_placement`'s inverse kinematics, which uses Drake; the rest is plain numpy).

A worker of another stature (`HumanConfig.stature`) has the arm length L, the crouch's and the
seat's pelvis heights and the gait's stride in proportion (`mannequin_scaling`); the angles are
the same.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hrsf_drake.adversary import AdversaryConfig
from hrsf_drake.hand_placement import rest_hand_posture
from hrsf_drake.human_motion import (
    COEXISTENCE, COLLABORATION, HumanScript, ScriptBuilder, bend_posture, jittered,
    make_human_script, reach_posture, uniform_in, with_seat, work_posture)
from hrsf_drake.mannequin import sitting_posture
from hrsf_drake.mannequin_scaling import REFERENCE_STATURE, scaled_posture, stature_scale

# Where a worker at its target faces (m, world): the middle of the table the robot stands on.
FACE = (0.35, 0.0)
# Shoulder to fingertip (m) of the 1.75 m mannequin: Z_SHOULDER - Z_FINGERTIP in
# models/mannequin/make_mannequin.py (1.43 - 0.68); another worker's is `arm_length`.
ARM_LENGTH = 0.75
# The thrust: the right arm, straight, from hanging to this flexion (rad; the hand then points a
# little below the shoulder, at the height of the tool over the block), the torso leaning in.
THRUST_FLEXION = 1.3
THRUST_LEAN = 0.15
# rest_hand: the right arm is first raised at the side (rad), then moved over the point
# `HAND_LIFT` (m) above it and lowered onto it: the hand meets the surface from above instead of
# sweeping through the side of the block.
HAND_RAISE = {"shoulder_right_abduction": 1.4, "elbow_right": 1.5}
HAND_LIFT = 0.10
# Crouching at the block: the pelvis 0.55 m down (at 1.75 m; `scaled_posture` for another
# stature), thighs forward, knees deeply bent.
CROUCH = {"pelvis_height": -0.55, "hip_left_flexion": 1.5, "hip_right_flexion": 1.5,
          "knee_left": 2.36, "knee_right": 2.36, "lumbar_pitch": 0.5, "neck_pitch": 0.3}


class _Builder(ScriptBuilder):
    """The script builder with every turn kept within +-1.5 pi (episodes that turn back and forth
    would wind the base_yaw joint past its +-2 pi)."""

    def turn_to(self, yaw: float, *, within: float = 1.5 * math.pi):
        super().turn_to(yaw, within=within)


def arm_length(stature: float = REFERENCE_STATURE) -> float:
    """Shoulder to fingertip (m) of a worker of `stature` (m): `ARM_LENGTH` in proportion."""
    return ARM_LENGTH * stature_scale(stature)


def thrust_time(hand_speed: float, stature: float = REFERENCE_STATURE) -> float:
    """The duration (s) of a thrust whose fingertip peaks at `hand_speed` (m/s), for a worker of
    `stature` (m)."""
    return 1.5 * THRUST_FLEXION * arm_length(stature) / hand_speed


def _face_yaw(x: float, y: float) -> float:
    return math.atan2(FACE[1] - y, FACE[0] - x)


def _act(builder: ScriptBuilder, config: AdversaryConfig, rng: np.random.Generator,
         end: float, stature: float) -> None:
    """Does `config.action` at the current spot for `action_time` (a thrust: repeatedly), as a
    worker of `stature` (m)."""
    hold = uniform_in(rng, config.action_time)
    action = config.action
    if action == "thrust":
        lean = {"lumbar_pitch": THRUST_LEAN}
        builder.posture(0.5, lean)
        duration = thrust_time(config.hand_speed, stature)
        stop = min(end, builder.t + hold)
        while builder.t + duration < stop:
            builder.posture(duration, {**lean, "shoulder_right_flexion": THRUST_FLEXION})
            builder.wait(float(rng.uniform(0.3, 0.6)))
            builder.posture(0.8, lean)
        builder.posture(0.5, {})
        return
    if action == "crouch":
        crouch = scaled_posture(CROUCH, stature)
        builder.posture(1.0, {k: v for k, v in crouch.items() if k != "pelvis_height"},
                        pelvis=crouch["pelvis_height"])
    elif action == "sit":
        builder.posture(1.2, with_seat({}, True),
                        pelvis=sitting_posture(stature)["pelvis_height"])
        builder.posture(float(rng.uniform(0.6, 1.0)), work_posture(rng, True))
    elif action == "rest_hand":
        # Up at the side, forward over the point, down onto it.
        x, y, z = config.hand_point
        base = builder.pose
        builder.posture(float(rng.uniform(0.6, 1.0)), HAND_RAISE)
        builder.posture(0.6, rest_hand_posture(base, (x, y, z + HAND_LIFT), stature))
        builder.posture(0.5, rest_hand_posture(base, (x, y, z), stature))
    elif action in ("reach", "bend"):
        posture = reach_posture(rng, False) if action == "reach" else bend_posture(rng, False)
        builder.posture(float(rng.uniform(0.6, 1.0)), posture)
    builder.wait(hold)
    if action in ("crouch", "sit"):
        builder.posture(1.0, {}, pelvis=0.0)
    elif action != "none":
        builder.posture(0.6, {})


def _behind(config: AdversaryConfig, gap: float) -> AdversaryConfig:
    """The spec moved `gap` m back along its line of approach (start and target)."""
    sx, sy = config.start
    tx, ty = config.target
    length = math.hypot(tx - sx, ty - sy) or 1.0
    ux, uy = (tx - sx) / length, (ty - sy) / length
    return dataclasses.replace(config, start=[sx - gap * ux, sy - gap * uy],
                               target=[tx - gap * ux, ty - gap * uy], companion_gap=0.0)


def adversary_script(config: AdversaryConfig, seed: int, *, duration: float,
                     sample_period: float = 0.02, worker: int = 0,
                     stature: float = REFERENCE_STATURE) -> HumanScript:
    """The script of open-loop worker `worker` (0, or 1 for the companion) of one episode, a
    worker of `stature` (m)."""
    if config.closed_loop:
        raise ValueError(f"adversary kind {config.kind!r} is closed-loop: it has no script")
    if worker == 1:
        if config.worker_count < 2:
            raise ValueError("the adversary has no second worker (companion_gap is 0)")
        # The same draws (one seed), so the second walks in step, `companion_gap` behind.
        config = _behind(config, config.companion_gap)
    elif worker != 0:
        raise ValueError(f"worker must be 0 or 1, got {worker}")
    rng = np.random.default_rng(seed)
    x0, y0 = jittered(rng, config.start, config.start_jitter)
    tx, ty = jittered(rng, config.target, config.target_jitter)
    builder = _Builder(x0, y0, math.atan2(ty - y0, tx - x0), stature=stature)
    builder.wait(uniform_in(rng, config.start_delay))
    builder.walk_to(tx, ty, config.speed)
    builder.turn_to(_face_yaw(tx, ty))
    arrival = builder.t
    _act(builder, config, rng, duration, stature)
    if config.kind == "leave_return":
        # Back the way it came by `retreat`, a short pause, and straight back to the target.
        length = math.hypot(tx - x0, ty - y0) or 1.0
        bx = tx - config.retreat * (tx - x0) / length
        by = ty - config.retreat * (ty - y0) / length
        builder.walk_to(bx, by, config.speed)
        builder.wait(uniform_in(rng, config.hold_time))
        builder.walk_to(tx, ty, config.speed)
        builder.turn_to(_face_yaw(tx, ty))
        _act(builder, config, rng, duration, stature)
    builder.wait(max(0.0, duration - builder.t))
    times = np.arange(0.0, builder.t + 1e-9, sample_period)
    phases = np.where(times < arrival, COEXISTENCE, COLLABORATION)
    return HumanScript(times=times, positions=builder.sample(times), phases=phases,
                       collaboration_start=arrival, cooperation_start=math.inf, sitting=(
                           config.action == "sit"), seed=seed)


def worker_scripts(human, seed: int, *, duration: float) -> list[HumanScript | None]:
    """Per worker of a HumanConfig, its script for `seed` (None for a closed-loop worker, which
    has none): the three-phase script without an adversary."""
    adversary = human.adversary
    if adversary is None:
        return [make_human_script(human, seed, duration=duration)]
    if adversary.closed_loop:
        return [None]
    return [adversary_script(adversary, seed, duration=duration, sample_period=human.sample_period,
                             worker=i, stature=human.stature)
            for i in range(adversary.worker_count)]
