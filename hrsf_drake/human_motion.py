"""The worker's scripted motion: a seeded, parameterised script through the paper's three phases.

1. coexistence: the worker starts far from the robot and walks to the engine block, while the robot
   heads for its first screw;
2. collaboration: at the engine block's far side, facing the robot, the worker works on the same
   workpiece: reaching over the block with one or both arms, bending over it, looking down; standing
   or (with `sitting_probability`) sitting on a stool;
3. cooperation: the worker walks to another spot of the shared workspace and works there (arm motions
   at a bench), until the end of the run.

Every random choice (start point, walking speed, timing, postures, reach targets) is drawn once from
the run's seed when the script is made, so that a seed repeats a run exactly. The result is the
mannequin's joint positions sampled on a fixed grid, in the order of `mannequin.joint_names()`
(`systems.human_motion.mannequin_position_order` maps it onto a plant's position vector), and
interpolated linearly between the samples: plain arrays, a few MB for a whole run.

A worker of another stature (`HumanConfig.stature`) has the same joint angles; the lengths that
go with the body scale with it (`mannequin_scaling`): the stride of its gait and the pelvis height
of sitting.

Plain numpy: no Drake.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from hrsf_drake.mannequin import SITTING, joint_names, sitting_posture
from hrsf_drake.mannequin_scaling import REFERENCE_STATURE, stature_scale
from hrsf_drake.scenario import HumanConfig

PHASES = ("coexistence", "collaboration", "cooperation")
COEXISTENCE, COLLABORATION, COOPERATION = range(3)

JOINTS = joint_names()
_INDEX = {name: i for i, name in enumerate(JOINTS)}

# Gait: stride length (m) of a full cycle (two steps) of the 1.75 m worker (0.8 stature; another
# worker's is in proportion, `stride`) and joint swing amplitudes (rad).
STRIDE = 1.4
HIP_SWING = 0.33
KNEE_SWING = 0.6
ARM_SWING = 0.3
TURN_RATE = 2.5  # rad/s when turning in place
# The longest script (s): the worker keeps working at the cooperation spot until then.
DEFAULT_DURATION = 240.0
# Where the worker of `human.enabled: false` stands for the whole run (world x, y in m): 30 m
# behind the robot, outside every sensor's range and view and every S_p, so that the Diagram is
# the same as with a worker and the cycle is the human-absent one.
ABSENT_SPOT = (-30.0, 0.0)


def stride(stature: float = REFERENCE_STATURE) -> float:
    """The gait's stride (m) of a worker of `stature` (m): `STRIDE` in proportion."""
    return STRIDE * stature_scale(stature)


def _smooth(u: np.ndarray) -> np.ndarray:
    """A smoothstep from 0 to 1 over u in [0, 1] (zero slope at both ends)."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def wrap_angle(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclasses.dataclass
class _Keyframe:
    """A posture held from `t` on (joint name -> value); motion between keyframes is smoothstep."""

    t: float
    posture: dict[str, float]


@dataclasses.dataclass(frozen=True, eq=False)
class HumanScript:
    """The sampled script: joint positions (T x n) in `JOINTS` order, and the phase per sample."""

    times: np.ndarray
    positions: np.ndarray
    phases: np.ndarray
    # Times (s) at which the collaboration and cooperation phases begin.
    collaboration_start: float
    cooperation_start: float
    sitting: bool
    seed: int

    def __deepcopy__(self, memo):
        return self  # immutable (its arrays are never written)

    @functools.cached_property
    def velocities(self) -> np.ndarray:
        """Joint velocities (T x n) at the samples, by central differences."""
        return np.gradient(self.positions, self.times, axis=0)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """q(t) and v(t): linear interpolation between the samples (held after the end, with zero
        velocity)."""
        if t >= self.times[-1]:
            return self.positions[-1].copy(), np.zeros(self.positions.shape[1])
        t = max(t, 0.0)
        k = min(int(np.searchsorted(self.times, t, side="right")) - 1, len(self.times) - 2)
        u = (t - self.times[k]) / (self.times[k + 1] - self.times[k])
        q = (1.0 - u) * self.positions[k] + u * self.positions[k + 1]
        v = (1.0 - u) * self.velocities[k] + u * self.velocities[k + 1]
        return q, v

    @property
    def end_time(self) -> float:
        return float(self.times[-1])

    def phase_at(self, t: float) -> int:
        if t < self.collaboration_start:
            return COEXISTENCE
        if t < self.cooperation_start:
            return COLLABORATION
        return COOPERATION

    def joint(self, name: str) -> np.ndarray:
        return self.positions[:, _INDEX[name]]


class ScriptBuilder:
    """Accumulates base motion and posture keyframes along a time line, for a worker of
    `stature` (m; the gait's stride)."""

    def __init__(self, x: float, y: float, yaw: float, *, stature: float = REFERENCE_STATURE):
        self.t = 0.0
        self.stride = stride(stature)
        # Base waypoints (t, x, y, yaw) joined by straight lines; walking segments add a gait.
        self.base: list[tuple[float, float, float, float]] = [(0.0, x, y, yaw)]
        self.walks: list[tuple[float, float, float]] = []  # (t0, t1, speed)
        self.keyframes: list[_Keyframe] = [_Keyframe(0.0, {})]
        self.pelvis: list[tuple[float, float]] = [(0.0, 0.0)]

    @property
    def pose(self):
        return self.base[-1][1:]

    def wait(self, duration: float):
        x, y, yaw = self.pose
        self.t += duration
        self.base.append((self.t, x, y, yaw))

    def turn_to(self, yaw: float, *, within: float = math.inf):
        """Turns the short way to `yaw`, or the long way where the short one would leave
        [-within, within] (the base_yaw joint's range)."""
        x, y, current = self.pose
        delta = wrap_angle(yaw - current)
        if abs(current + delta) > within:
            delta -= math.copysign(2.0 * math.pi, delta)
        self.t += max(abs(delta) / TURN_RATE, 0.05)
        self.base.append((self.t, x, y, current + delta))

    def walk_to(self, x: float, y: float, speed: float):
        x0, y0, _ = self.pose
        distance = math.hypot(x - x0, y - y0)
        if distance < 1e-3:
            return
        self.turn_to(math.atan2(y - y0, x - x0))
        _, _, yaw = self.pose
        t0 = self.t
        self.t += distance / speed
        self.base.append((self.t, x, y, yaw))
        self.walks.append((t0, self.t, speed))

    def posture(self, duration: float, posture: dict[str, float], pelvis: float | None = None):
        """Move to `posture` (joints not named go back to 0) over `duration`, from now, and the
        pelvis to height offset `pelvis` (m) at the same time if given."""
        self.keyframes.append(_Keyframe(self.t, dict(self.keyframes[-1].posture)))
        if pelvis is not None:
            self.pelvis.append((self.t, self.pelvis[-1][1]))
        self.t += duration
        self.keyframes.append(_Keyframe(self.t, dict(posture)))
        if pelvis is not None:
            self.pelvis.append((self.t, pelvis))
        x, y, yaw = self.pose
        self.base.append((self.t, x, y, yaw))

    def sample(self, times: np.ndarray) -> np.ndarray:
        q = np.zeros((len(times), len(JOINTS)))
        base = np.array(self.base)
        # Straight lines between base waypoints (yaw already unwrapped by turn_to).
        for column, name in ((1, "base_x"), (2, "base_y"), (3, "base_yaw")):
            q[:, _INDEX[name]] = np.interp(times, base[:, 0], base[:, column])
        pelvis = np.array(self.pelvis)
        q[:, _INDEX["pelvis_height"]] = _interp_smooth(times, pelvis[:, 0], pelvis[:, 1])
        names = sorted({n for k in self.keyframes for n in k.posture})
        kt = np.array([k.t for k in self.keyframes])
        for name in names:
            values = np.array([k.posture.get(name, 0.0) for k in self.keyframes])
            q[:, _INDEX[name]] += _interp_smooth(times, kt, values)
        for t0, t1, speed in self.walks:
            inside = (times >= t0) & (times <= t1)
            tau = times[inside] - t0
            # The gait fades in and out over a quarter cycle at each end.
            fade = np.minimum(1.0, np.minimum(tau, t1 - times[inside]) * 4.0 * speed / self.stride)
            phi = 2.0 * math.pi * speed / self.stride * tau
            for name, offset in gait_offsets(phi, fade).items():
                q[inside, _INDEX[name]] += offset
        return q


def gait_offsets(phi, fade) -> dict[str, np.ndarray]:
    """The gait's joint offsets at gait phase `phi` (rad; 2 pi per stride, `stride`) with
    amplitude `fade` in [0, 1] (0 standing, 1 walking), added to the posture of the joints named."""
    swing = np.sin(phi) * fade
    offsets = {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        offsets[f"hip_{side}_flexion"] = sign * HIP_SWING * swing
        knee = np.maximum(0.0, np.sin(phi - sign * math.pi / 2)) * fade
        offsets[f"knee_{side}"] = KNEE_SWING * knee
        offsets[f"shoulder_{side}_flexion"] = -(sign * ARM_SWING * swing)
        offsets[f"elbow_{side}"] = 0.25 * fade
    return offsets


def _interp_smooth(times: np.ndarray, knot_t: np.ndarray, knot_v: np.ndarray) -> np.ndarray:
    """Piecewise smoothstep interpolation through knots (constant outside)."""
    order = np.argsort(knot_t, kind="stable")
    knot_t, knot_v = knot_t[order], knot_v[order]
    result = np.full(len(times), knot_v[-1], dtype=float)
    result[times <= knot_t[0]] = knot_v[0]
    for i in range(len(knot_t) - 1):
        t0, t1 = knot_t[i], knot_t[i + 1]
        inside = (times >= t0) & (times < t1)
        if t1 > t0:
            u = _smooth((times[inside] - t0) / (t1 - t0))
        else:
            u = np.ones(inside.sum())
        result[inside] = knot_v[i] + (knot_v[i + 1] - knot_v[i]) * u
    return result


def uniform_in(rng: np.random.Generator, bounds) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def jittered(rng: np.random.Generator, point: list[float], jitter: float) -> tuple[float, float]:
    return (point[0] + float(rng.uniform(-jitter, jitter)),
            point[1] + float(rng.uniform(-jitter, jitter)))


def reach_posture(rng: np.random.Generator, sitting: bool) -> dict[str, float]:
    """A reach over the engine block with one or both arms, the torso leaning in."""
    side = rng.choice(["left", "right", "both"])
    posture = {"lumbar_pitch": float(rng.uniform(0.1, 0.35)),
               "neck_pitch": float(rng.uniform(0.2, 0.5)),
               "lumbar_yaw": float(rng.uniform(-0.2, 0.2))}
    for s in ("left", "right"):
        if side in (s, "both"):
            posture[f"shoulder_{s}_flexion"] = float(rng.uniform(0.9, 1.45))
            posture[f"elbow_{s}"] = float(rng.uniform(0.15, 0.7))
            posture[f"wrist_{s}"] = float(rng.uniform(-0.3, 0.3))
        else:
            posture[f"shoulder_{s}_flexion"] = float(rng.uniform(0.2, 0.5))
            posture[f"elbow_{s}"] = float(rng.uniform(0.8, 1.4))
    return with_seat(posture, sitting)


def _both_hands(rng: np.random.Generator, sitting: bool, *, lumbar, neck, shoulder, elbow
                ) -> dict[str, float]:
    """A symmetric two-handed posture, each joint drawn from its (low, high) range."""
    posture = {"lumbar_pitch": uniform_in(rng, lumbar), "neck_pitch": uniform_in(rng, neck)}
    for s in ("left", "right"):
        posture[f"shoulder_{s}_flexion"] = uniform_in(rng, shoulder)
        posture[f"elbow_{s}"] = uniform_in(rng, elbow)
    return with_seat(posture, sitting)


def bend_posture(rng: np.random.Generator, sitting: bool) -> dict[str, float]:
    """Bending over the block, both hands on its top."""
    return _both_hands(rng, sitting, lumbar=(0.35, 0.6), neck=(0.3, 0.6), shoulder=(0.5, 0.9),
                       elbow=(0.3, 0.7))


def work_posture(rng: np.random.Generator, sitting: bool) -> dict[str, float]:
    """Working at chest height with both hands (at the block or a bench)."""
    return _both_hands(rng, sitting, lumbar=(0.0, 0.2), neck=(0.2, 0.5), shoulder=(0.3, 0.7),
                       elbow=(1.0, 1.6))


def with_seat(posture: dict[str, float], sitting: bool) -> dict[str, float]:
    """Adds the sitting legs (hips and knees from `mannequin.SITTING`) to an upper-body posture."""
    if sitting:
        for name, value in SITTING.items():
            if name.startswith(("hip_", "knee_")):
                posture[name] = value
    return posture


def _absent_script(config: HumanConfig, seed: int, duration: float) -> HumanScript:
    builder = ScriptBuilder(*ABSENT_SPOT, 0.0, stature=config.stature)
    builder.wait(duration)
    times = np.arange(0.0, builder.t + 1e-9, config.sample_period)
    return HumanScript(times=times, positions=builder.sample(times),
                       phases=np.full(len(times), COEXISTENCE), collaboration_start=duration,
                       cooperation_start=duration, sitting=False, seed=seed)


def make_human_script(config: HumanConfig, seed: int, *,
                      duration: float = DEFAULT_DURATION) -> HumanScript:
    """The worker's script for one run, drawn from `seed` (with `config.enabled` false: standing
    still at ABSENT_SPOT for `duration`)."""
    if not config.enabled:
        return _absent_script(config, seed, duration)
    rng = np.random.default_rng(seed)
    x0, y0 = jittered(rng, config.start, config.start_jitter)
    work_x, work_y = jittered(rng, config.work_spot, config.work_jitter)
    coop_x, coop_y = jittered(rng, config.cooperation_spot, config.cooperation_jitter)
    speed = uniform_in(rng, config.walking_speed)
    sitting = bool(rng.random() < config.sitting_probability)
    builder = ScriptBuilder(x0, y0, math.atan2(work_y - y0, work_x - x0), stature=config.stature)

    # 1. coexistence: wait, walk to the engine block, face the robot (which stands at -x).
    builder.wait(uniform_in(rng, config.start_delay))
    builder.walk_to(work_x, work_y, speed)
    builder.turn_to(math.pi)
    collaboration_start = builder.t

    # 2. collaboration: sit down if sitting, then reach, bend and work until the time is up.
    end = collaboration_start + uniform_in(rng, config.collaboration_time)
    if sitting:
        builder.posture(1.2, with_seat({}, True),
                        pelvis=sitting_posture(config.stature)["pelvis_height"])
    actions = (reach_posture, bend_posture, work_posture)
    while builder.t < end - 1.0:
        action = actions[int(rng.integers(len(actions)))]
        builder.posture(float(rng.uniform(0.6, 1.0)), action(rng, sitting))
        builder.wait(float(rng.uniform(0.8, 2.0)))
    builder.posture(0.8, with_seat({}, sitting))
    if sitting:
        builder.posture(1.2, {}, pelvis=0.0)
    cooperation_start = builder.t

    # 3. cooperation: walk to the other spot and work there until the script ends.
    builder.walk_to(coop_x, coop_y, speed)
    builder.turn_to(float(rng.uniform(-math.pi, math.pi)))
    while builder.t < duration - 2.0:
        builder.posture(float(rng.uniform(0.6, 1.0)), work_posture(rng, False))
        builder.wait(float(rng.uniform(1.0, 3.0)))
    builder.wait(max(0.0, duration - builder.t))

    times = np.arange(0.0, builder.t + 1e-9, config.sample_period)
    positions = builder.sample(times)
    phases = np.where(times < collaboration_start, COEXISTENCE,
                      np.where(times < cooperation_start, COLLABORATION, COOPERATION))
    return HumanScript(times=times, positions=positions, phases=phases,
                       collaboration_start=collaboration_start,
                       cooperation_start=cooperation_start, sitting=sitting, seed=seed)
