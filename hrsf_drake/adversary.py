"""Adversarial workers: the schema of one worker spec and the named library (`sims/workers.yaml`).

A spec (`AdversaryConfig`) replaces the scripted three-phase worker of `human_motion.py` with a
short, seeded episode built to test the margins of S_p: a worker who walks at the walking speed of
ISO 13855 (1.6 m/s) straight at the tool and keeps following it, a hand thrust at the hand-arm speed
(2.0 m/s) from within 0.5 m, entries from each side, postures at the engine block, a worker who
stands just outside the approach's S_p and then steps in, one who leaves and comes straight back,
and two workers one behind the other. Every random choice is drawn from the episode's seed.

Kinds:
- open loop, scripts made by `adversary_scripts.adversary_script` (the keyframe and gait machinery
  of `human_motion.py`): `approach` (walk from `start` to `target`, then do `action` there),
  `leave_return` (approach and work, walk `retreat` m back the way it came, come straight back and
  do `action` again);
- closed loop, `systems/closed_loop_worker.py` (reads the robot's true state and the approach's far
  S_p): `follow_tool` (walk at `speed` straight at the tool, reach for it, keep following it),
  `stand_outside` (walk in until the body is `margin` outside S_p from the robot's protective
  cuboid, stay there for `hold_time` while the robot moves, then step in and reach as
  `follow_tool`), `lunge` (stand as `stand_outside`, then, at the first moment after `hold_time`
  that the tool moves faster than `tool_speed` (or, with `still_time`, once the tool has stood
  still for that long: just before the robot starts again after a dwell), walk at `speed`
  straight at the tool without slowing to a stop and thrust the hand nearer to it at the tool at
  `hand_speed`, following it; `lead_hand`: the arms already point at the tool while it stands, so
  the hand leads the whole approach).

`companion_gap` > 0 adds a second worker (open-loop kinds only) who walks the same script
`companion_gap` m behind the first along the line of approach (and as much later).

Plain Python: no Drake. (No `from __future__ import annotations`: Drake's YAML loader needs real
types.)
"""

import dataclasses
from pathlib import Path

from hrsf_drake import iso13855
from hrsf_drake.config_loading import ConfigError, load_typed, read_yaml, require

OPEN_LOOP = ("approach", "leave_return")
CLOSED_LOOP = ("follow_tool", "stand_outside", "lunge")
KINDS = OPEN_LOOP + CLOSED_LOOP
# What an open-loop worker does at its target (adversary_scripts.py): nothing, reach over the
# block, bend over it, crouch or sit at it, thrust a hand into the robot's path at `hand_speed`, or
# rest the right hand on `hand_point` (the clamp of a hand between the tool and the workpiece).
ACTIONS = ("none", "reach", "bend", "crouch", "sit", "thrust", "rest_hand")

DEFAULT_WORKERS_FILE = Path(__file__).resolve().parents[1] / "sims" / "workers.yaml"


@dataclasses.dataclass
class AdversaryConfig:
    """One adversarial worker (see the module docstring for the kinds). Points are [x, y] in the
    world frame (m); ranges [min, max] are drawn uniformly from the episode's seed."""

    kind: str = "approach"
    # Where the worker appears and the half-width of the uniform square it is drawn from.
    start: list[float] = dataclasses.field(default_factory=lambda: [3.0, 0.0])
    start_jitter: float = 0.1
    # Open loop: where the worker walks to (the base's point on the floor), and its jitter.
    target: list[float] = dataclasses.field(default_factory=lambda: [1.3, 0.0])
    target_jitter: float = 0.03
    start_delay: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.5])
    # Walking speed (m/s): at most ISO 13855's 1.6 m/s.
    speed: float = 1.6
    # Open loop: what the worker does at the target (ACTIONS), for how long it keeps the posture.
    action: str = "none"
    action_time: list[float] = dataclasses.field(default_factory=lambda: [2.0, 3.0])
    # The fingertip's peak speed (m/s) of a thrust or a closed-loop reach: at most 2.0 m/s.
    hand_speed: float = 2.0
    # rest_hand: the point [x, y, z] (world, m) where the right hand's centre rests, back up (on a
    # surface of the cell, e.g. the engine block's top under a screw: 1.12 m is 2 cm above it).
    hand_point: list[float] = dataclasses.field(default_factory=list)
    # stand_outside, lunge: the gap (m) between the body and S_p while the worker stands.
    margin: float = 0.05
    # stand_outside: how long (s) it stands outside S_p (lunge: at least); leave_return: how long
    # it stays away.
    hold_time: list[float] = dataclasses.field(default_factory=lambda: [1.5, 2.5])
    # lunge: it steps in only while the tool point moves faster than this (m/s, the robot's true
    # state), and with `lead_hand` its arms point at the tool while it stands.
    tool_speed: float = 0.2
    lead_hand: bool = False
    # lunge: [0, 0]: it steps in while the tool moves; else once the tool has been still (slower
    # than `tool_speed`) for a time drawn from this range (s), i.e. timed to the robot's dwell.
    still_time: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    # leave_return: how far (m) the worker walks away before coming back.
    retreat: float = 1.5
    # > 0: a second worker walking the same script this far (m) behind the first.
    companion_gap: float = 0.0
    # The episode's simulated time (s): short, so that a matrix of thousands stays affordable.
    duration: float = 10.0
    # Free text: what the member tests, and what a method cannot see (e.g. occlusion).
    note: str = ""

    @property
    def closed_loop(self) -> bool:
        return self.kind in CLOSED_LOOP

    @property
    def worker_count(self) -> int:
        return 2 if self.companion_gap > 0 else 1

    def validate(self):
        require(self.kind in KINDS, "kind", f"must be one of {KINDS}, got {self.kind!r}")
        require(self.action in ACTIONS, "action", f"must be one of {ACTIONS}, got {self.action!r}")
        require((len(self.hand_point) == 3 and all(abs(v) <= 10 for v in self.hand_point))
                if self.action == "rest_hand" else not self.hand_point, "hand_point",
                f"needs [x, y, z] within +-10 m for action rest_hand (and only for it), got "
                f"{self.hand_point}")
        for name in ("start", "target"):
            value = getattr(self, name)
            require(len(value) == 2 and all(abs(v) <= 10 for v in value), name,
                    f"needs [x, y] within +-10 m, got {value}")
        for name in ("start_jitter", "target_jitter"):
            value = getattr(self, name)
            require(0 <= value <= 1, name, f"must be in [0, 1] m, got {value}")
        for name, high in (("start_delay", 30.0), ("action_time", 60.0), ("hold_time", 60.0),
                           ("still_time", 60.0)):
            value = getattr(self, name)
            require(len(value) == 2 and 0 <= value[0] <= value[1] <= high, name,
                    f"needs 0 <= min <= max <= {high} s, got {value}")
        require(0 < self.speed <= iso13855.WALKING_SPEED, "speed",
                f"must be in (0, {iso13855.WALKING_SPEED}] m/s (ISO 13855), got {self.speed}")
        require(0 < self.hand_speed <= iso13855.HAND_ARM_SPEED, "hand_speed",
                f"must be in (0, {iso13855.HAND_ARM_SPEED}] m/s (ISO 13855), got "
                f"{self.hand_speed}")
        require(0 <= self.margin <= 1, "margin", f"must be in [0, 1] m, got {self.margin}")
        require(0 < self.tool_speed <= 3, "tool_speed",
                f"must be in (0, 3] m/s, got {self.tool_speed}")
        require(0 < self.retreat <= 5, "retreat", f"must be in (0, 5] m, got {self.retreat}")
        require(0 <= self.companion_gap <= 5, "companion_gap",
                f"must be in [0, 5] m, got {self.companion_gap}")
        require(not (self.closed_loop and self.companion_gap > 0), "companion_gap",
                f"a second worker needs an open-loop kind {OPEN_LOOP}, not {self.kind!r}")
        require(0 < self.duration <= 120, "duration",
                f"must be in (0, 120] s, got {self.duration}")


def worker_names(filename: str | Path = DEFAULT_WORKERS_FILE) -> list[str]:
    """The names of the workers in a workers file, in file order."""
    data = read_yaml(filename, "the workers file")
    if not isinstance(data, dict):
        raise ConfigError(f"{filename}: expected a mapping of worker names to specs")
    return list(data)


def load_worker(name: str, filename: str | Path = DEFAULT_WORKERS_FILE) -> AdversaryConfig:
    """The named worker of a workers file (errors name the file, the worker and the field)."""
    names = worker_names(filename)
    if name not in names:
        raise ConfigError(f"{filename}: no worker named {name!r}; it has {names}")
    return load_typed(AdversaryConfig, filename=filename, child_name=name)


def with_worker(scenario, adversary: AdversaryConfig | None):
    """The scenario with `adversary` as its worker, its episode capped at the worker's duration."""
    if adversary is None:
        return scenario
    human = dataclasses.replace(scenario.human, adversary=adversary)
    simulation = dataclasses.replace(scenario.simulation, max_time=min(
        scenario.simulation.max_time, adversary.duration))
    result = dataclasses.replace(scenario, human=human, simulation=simulation)
    human.validate()
    return result


def worker_count(human) -> int:
    """How many workers a HumanConfig has."""
    return 1 if human.adversary is None else human.adversary.worker_count
