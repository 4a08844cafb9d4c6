"""Random scenes for the synthetic perception dataset: the worker's pose, place and clothing, the
robot's pose, the lighting and the clutter.

Everything is drawn from a `numpy.random.Generator`, so a seed fixes a scene. The worker stands
(or sits, reaches, walks, bends) at a horizontal distance of `min_distance`..`max_distance` from
the camera, inside its horizontal field of view, outside the table; the robot takes a random pose
(it occludes the worker from the camera behind it).

Pose classes, and the paper's measurement categories they stand for (`POSE_CATEGORY`): standing and
sitting are the static postures; reaching, walking and bending the dynamic moves (sampled as single
frames: no motion blur).

Plain Python and numpy: no Drake.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hrsf_drake.body_regions import MANNEQUIN_PARTS

POSE_CLASSES = ("standing", "sitting", "reaching", "walking", "bending")
POSE_CATEGORY = {"standing": "standing", "sitting": "sitting", "reaching": "dynamic",
                 "walking": "dynamic", "bending": "dynamic"}

# Where the worker may not stand: the table's footprint (cell.urdf: x -0.30..1.00, y -0.50..0.50)
# grown by a body's half-depth.
TABLE_KEEP_OUT = (-0.50, 1.20, -0.70, 0.70)

# The iiwa's joint limits (rad), models/iiwa7/iiwa7.urdf.
IIWA_LIMITS = np.array([2.96706, 2.0944, 2.96706, 2.0944, 2.96706, 2.0944, 3.05433])
IIWA_HOME = np.array([-1.2, 0.2, 0.0, -1.5, 0.0, 1.3, 0.0])

Rgba = tuple[float, float, float, float]


@dataclasses.dataclass(frozen=True)
class WorkerSample:
    pose_class: str
    joints: dict[str, float]  # mannequin joint positions (base_x, base_y, base_yaw included)
    distance: float  # m, horizontal distance from the camera to the base (floor under the pelvis)
    colors: dict[str, Rgba] | None  # part name -> diffuse colour; None keeps the model's colours


@dataclasses.dataclass(frozen=True)
class SceneSample:
    worker: WorkerSample | None  # None: nobody in view
    q_robot: np.ndarray  # (7,) iiwa joint positions
    floor_color: Rgba


@dataclasses.dataclass(frozen=True)
class Light:
    type: str  # "directional" or "point"
    vector: tuple[float, float, float]  # direction (directional) or position (point) in `frame`
    intensity: float
    color: tuple[float, float, float]
    frame: str = "world"  # "world" or "camera"


@dataclasses.dataclass(frozen=True)
class Clutter:
    """An anchored box in the cell: background and occluder."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float
    color: Rgba


@dataclasses.dataclass(frozen=True)
class Environment:
    """What stays fixed over a chunk of frames: lights, background colour and clutter."""

    lights: tuple[Light, ...]
    clear_color: tuple[float, float, float]
    clutter: tuple[Clutter, ...]


def _u(rng, low, high) -> float:
    return float(rng.uniform(low, high))


def sample_joints(rng: np.random.Generator, pose_class: str) -> dict[str, float]:
    """Joint angles (not the base) for a pose class, within the mannequin's joint limits."""
    d = math.radians
    j: dict[str, float] = {
        "neck_pitch": _u(rng, d(-15), d(30)), "neck_yaw": _u(rng, d(-50), d(50)),
        "lumbar_yaw": _u(rng, d(-20), d(20)), "lumbar_roll": _u(rng, d(-8), d(8)),
        "lumbar_pitch": _u(rng, d(-5), d(12)),
    }
    for side in ("left", "right"):
        j[f"shoulder_{side}_flexion"] = _u(rng, d(-15), d(25))
        j[f"shoulder_{side}_abduction"] = _u(rng, d(0), d(20))
        j[f"shoulder_{side}_rotation"] = _u(rng, d(-20), d(30))
        j[f"elbow_{side}"] = _u(rng, d(0), d(50))
        j[f"wrist_{side}"] = _u(rng, d(-20), d(20))
        j[f"hip_{side}_flexion"] = _u(rng, d(-5), d(8))
        j[f"hip_{side}_abduction"] = _u(rng, d(0), d(8))
        j[f"knee_{side}"] = _u(rng, d(0), d(8))
    if pose_class == "standing":
        pass
    elif pose_class == "sitting":
        j["pelvis_height"] = _u(rng, -0.44, -0.38)
        for side in ("left", "right"):
            j[f"hip_{side}_flexion"] = _u(rng, d(80), d(100))
            j[f"knee_{side}"] = _u(rng, d(75), d(105))
            j[f"elbow_{side}"] = _u(rng, d(40), d(110))
            j[f"shoulder_{side}_flexion"] = _u(rng, d(-10), d(45))
    elif pose_class == "reaching":
        sides = [s for s in ("left", "right") if rng.random() < 0.7] or ["right"]
        for side in sides:
            j[f"shoulder_{side}_flexion"] = _u(rng, d(40), d(120))
            j[f"shoulder_{side}_abduction"] = _u(rng, d(0), d(50))
            j[f"elbow_{side}"] = _u(rng, d(0), d(60))
        j["lumbar_pitch"] = _u(rng, d(0), d(30))
    elif pose_class == "walking":
        swing = _u(rng, d(10), d(30))
        lead, back = ("left", "right") if rng.random() < 0.5 else ("right", "left")
        j[f"hip_{lead}_flexion"] = swing
        j[f"hip_{back}_flexion"] = -_u(rng, d(5), d(18))
        j[f"knee_{back}"] = _u(rng, d(10), d(50))
        j[f"knee_{lead}"] = _u(rng, d(0), d(20))
        j[f"shoulder_{back}_flexion"] = swing * _u(rng, 0.5, 1.2)
        j[f"shoulder_{lead}_flexion"] = -swing * _u(rng, 0.5, 1.2)
    elif pose_class == "bending":
        j["lumbar_pitch"] = _u(rng, d(30), d(70))
        j["neck_pitch"] = _u(rng, d(-40), d(10))
        for side in ("left", "right"):
            j[f"shoulder_{side}_flexion"] = _u(rng, d(20), d(100))
            j[f"elbow_{side}"] = _u(rng, d(0), d(40))
            j[f"hip_{side}_flexion"] = _u(rng, d(0), d(25))
            j[f"knee_{side}"] = _u(rng, d(0), d(30))
    else:
        raise ValueError(f"unknown pose class {pose_class!r}; expected one of {POSE_CLASSES}")
    return j


def _in_keep_out(x: float, y: float) -> bool:
    x0, x1, y0, y1 = TABLE_KEEP_OUT
    return x0 <= x <= x1 and y0 <= y <= y1


def _in_clutter(x: float, y: float, clutter) -> bool:
    return any(math.hypot(x - c.center[0], y - c.center[1]) < 0.5 * max(c.size[:2]) + 0.3
               for c in clutter)


def sample_place(rng: np.random.Generator, p_WC: np.ndarray, view_yaw: float, half_fov: float,
                 min_distance: float, max_distance: float,
                 clutter: tuple[Clutter, ...] = ()) -> tuple[float, float, float]:
    """(x, y, distance): a floor point at a horizontal distance from the camera in
    [min_distance, max_distance], at a bearing within `half_fov` (rad) of the camera's `view_yaw`,
    outside the table and the clutter (walls excepted: the worker may stand in front of them)."""
    boxes = tuple(c for c in clutter if max(c.size[:2]) < 3.0)
    for _ in range(1000):
        distance = _u(rng, min_distance, max_distance)
        bearing = view_yaw + _u(rng, -half_fov, half_fov)
        x = p_WC[0] + distance * math.cos(bearing)
        y = p_WC[1] + distance * math.sin(bearing)
        if not _in_keep_out(x, y) and not _in_clutter(x, y, boxes):
            return x, y, distance
    raise RuntimeError("could not place the worker outside the table")


SKIN_TONES = [(0.96, 0.80, 0.69), (0.87, 0.70, 0.58), (0.76, 0.57, 0.45), (0.62, 0.44, 0.32),
              (0.45, 0.30, 0.21), (0.33, 0.22, 0.15)]
HAIR = [(0.10, 0.08, 0.06), (0.30, 0.22, 0.15), (0.55, 0.40, 0.22), (0.80, 0.70, 0.45),
        (0.55, 0.55, 0.55), (0.85, 0.85, 0.82)]


def _jitter(rng, rgb, amount=0.05) -> Rgba:
    c = np.clip(np.asarray(rgb) + rng.uniform(-amount, amount, 3), 0, 1)
    return (float(c[0]), float(c[1]), float(c[2]), 1.0)


def _random_color(rng) -> Rgba:
    # Clothing: anything from dark to saturated, with a bias to the dull colours of work wear.
    if rng.random() < 0.4:
        v = rng.uniform(0.05, 0.8)
        return _jitter(rng, (v, v, v), 0.04)
    hsv = (rng.uniform(0, 1), rng.uniform(0.2, 1.0), rng.uniform(0.15, 1.0))
    return _jitter(rng, _hsv_to_rgb(*hsv), 0.0)


def _hsv_to_rgb(h, s, v):
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    return [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]


def sample_clothing(rng: np.random.Generator) -> dict[str, Rgba] | None:
    """Diffuse colours per mannequin part: skin, hair, shirt (long or short sleeves), trousers, shoes,
    sometimes a high-visibility vest; a quarter of the samples keep the model's own colours (None),
    and a few give every part its own random colour."""
    r = rng.random()
    if r < 0.25:
        return None
    if r < 0.33:
        return {part: _random_color(rng) for part in MANNEQUIN_PARTS}
    skin = _jitter(rng, SKIN_TONES[rng.integers(len(SKIN_TONES))])
    hair = _jitter(rng, HAIR[rng.integers(len(HAIR))])
    shirt, trousers, shoes = _random_color(rng), _random_color(rng), _random_color(rng)
    vest = _jitter(rng, [(0.95, 0.85, 0.05), (1.0, 0.45, 0.05)][rng.integers(2)]) \
        if rng.random() < 0.15 else None
    long_sleeves = rng.random() < 0.6
    colors: dict[str, Rgba] = {}
    for part in MANNEQUIN_PARTS:
        if part == "skull":
            c = hair if rng.random() < 0.85 else _random_color(rng)  # hair, or a cap / helmet
        elif part in ("face", "neck") or part.startswith("hand"):
            c = skin if not (part.startswith("hand") and rng.random() < 0.3) else _random_color(rng)
        elif part.startswith("lower_arm"):
            c = shirt if long_sleeves else skin
        elif part.startswith(("upper_arm", "shoulder")):
            c = shirt
        elif part in ("chest", "abdomen", "upper_back", "lower_back"):
            c = vest if vest is not None else shirt
        elif part.startswith("foot"):
            c = shoes
        else:  # pelvis, thighs, lower legs
            c = trousers
        colors[part] = c
    return colors


def sample_robot(rng: np.random.Generator) -> np.ndarray:
    """iiwa joint positions: near home or the screwing poses a third of the time, else random."""
    if rng.random() < 0.35:
        return IIWA_HOME + rng.normal(0, 0.3, 7)
    return rng.uniform(-0.8, 0.8, 7) * IIWA_LIMITS


def sample_scene(rng: np.random.Generator, *, p_WC: np.ndarray, view_yaw: float, half_fov: float,
                 min_distance: float = 1.0, max_distance: float = 6.0,
                 pose_class: str | None = None, empty_probability: float = 0.03,
                 clutter: tuple[Clutter, ...] = ()) -> SceneSample:
    """A random scene (see the module docstring). `pose_class` None draws one uniformly."""
    floor = _jitter(rng, (rng.uniform(0.3, 0.75),) * 3, 0.06)
    q_robot = np.clip(sample_robot(rng), -IIWA_LIMITS, IIWA_LIMITS)
    if pose_class is None and rng.random() < empty_probability:
        return SceneSample(None, q_robot, floor)
    pose_class = pose_class or POSE_CLASSES[rng.integers(len(POSE_CLASSES))]
    x, y, distance = sample_place(rng, p_WC, view_yaw, half_fov, min_distance, max_distance,
                                  clutter)
    joints = sample_joints(rng, pose_class)
    joints.update(base_x=x, base_y=y, base_yaw=_u(rng, -math.pi, math.pi))
    return SceneSample(WorkerSample(pose_class, joints, distance, sample_clothing(rng)),
                       q_robot, floor)


def sample_environment(rng: np.random.Generator, *, p_WC: np.ndarray, view_yaw: float,
                       max_clutter: int = 4) -> Environment:
    """Lights (a head light on the camera and one or two in the cell), a background colour and
    0..max_clutter boxes in the camera's view."""
    lights = [Light("directional", (0.0, 0.0, 1.0), _u(rng, 0.25, 0.8),
                    tuple(float(c) for c in np.clip(1 - rng.uniform(0, 0.15, 3), 0, 1)), "camera")]
    for i in range(int(rng.integers(1, 3))):
        color = tuple(float(c) for c in np.clip(1 - rng.uniform(0, 0.25, 3), 0, 1))
        if i == 0 or rng.random() < 0.5:
            direction = (_u(rng, -0.6, 0.6), _u(rng, -0.6, 0.6), -1.0)
            lights.append(Light("directional", direction, _u(rng, 0.5, 1.2), color))
        else:
            position = (_u(rng, -1, 6), _u(rng, -3, 3), _u(rng, 2.5, 4.0))
            lights.append(Light("point", position, _u(rng, 0.3, 1.0), color))
    clear = tuple(float(c) for c in rng.uniform(0.2, 0.95, 3))
    clutter = []
    for _ in range(int(rng.integers(0, max_clutter + 1))):
        distance = _u(rng, 1.5, 8.0)
        bearing = view_yaw + _u(rng, -0.8, 0.8)
        x, y = p_WC[0] + distance * math.cos(bearing), p_WC[1] + distance * math.sin(bearing)
        if _in_keep_out(x, y):
            continue
        size = (_u(rng, 0.2, 1.2), _u(rng, 0.2, 1.2), _u(rng, 0.3, 1.9))
        clutter.append(Clutter((x, y, size[2] / 2), size, _u(rng, -math.pi, math.pi),
                               _random_color(rng)))
    if rng.random() < 0.5:  # a wall at the far end of the walking area
        d = _u(rng, 6.5, 9.0)
        x, y = p_WC[0] + d * math.cos(view_yaw), p_WC[1] + d * math.sin(view_yaw)
        clutter.append(Clutter((x, y, 1.5), (0.1, 12.0, 3.0), view_yaw, _random_color(rng)))
    return Environment(tuple(lights), clear, tuple(clutter))
