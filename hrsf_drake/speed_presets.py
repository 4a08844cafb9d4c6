"""Speed-cap presets: the largest Cartesian robot speed z_dot_max allowed near each body region.

- `paper`: the paper's Table "velocity_body" (Bricher and Mueller 2025), measured with a force gauge on
  the real iiwa for the screwing task. It names six regions; the others (face, neck, back/shoulders,
  abdomen, pelvis) get the table's most restrictive value, 50 mm/s, so that an unnamed region never
  gets more speed than the table allows anywhere.
- `iso`: derived from the ISO/TS 15066 formulas (`iso15066.allowed_speed`) for the scenario's
  authored robot (the iiwa by default) and its screwdriver, for quasi-static contact as the paper
  does (the more conservative limits).
- `simulated`: the simulated counterpart of the paper's table, measured by `sims/contact_forces.py`
  (the largest swept speed at which both contact experiments stay inside Table A.2) and committed
  as `models/presets/simulated_speeds.json` (`SIMULATED_PRESET_PATH`).

A body point with no region (a whole-body method) gets the preset's most restrictive speed.

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from pathlib import Path

from hrsf_drake import iso15066, model_paths
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.robots import IIWA7, RobotSpec

R = BodyRegion

# The paper's Table "velocity_body" (mm/s), as printed.
PAPER_TABLE_MM_S: dict[str, tuple[tuple[BodyRegion, ...], float]] = {
    "Skull/Forehead": ((R.SKULL_FOREHEAD,), 50),
    "Hand/Fingers/Lower Arms": ((R.HANDS, R.LOWER_ARMS), 100),
    "Chest": ((R.CHEST,), 100),
    "Upper Arms": ((R.UPPER_ARMS,), 100),
    "Thighs": ((R.THIGHS,), 200),
    "Lower Legs": ((R.LOWER_LEGS,), 50),
}


@dataclasses.dataclass(frozen=True)
class SpeedPreset:
    """z_dot_max (m/s) for every body region."""

    name: str
    speeds: Mapping[BodyRegion, float]
    source: str
    # Regions the source does not name, given the most restrictive value.
    filled: frozenset[BodyRegion] = frozenset()

    def __post_init__(self):
        missing = [r.value for r in BodyRegion if r not in self.speeds]
        if missing:
            raise ValueError(f"speed preset {self.name!r} has no speed for regions {missing}")
        for region, speed in self.speeds.items():
            if not (speed > 0 and math.isfinite(speed)):
                raise ValueError(f"speed preset {self.name!r}: speed for {region.value} must be a "
                                 f"finite value > 0 m/s, got {speed}")

    @property
    def most_restrictive(self) -> float:
        return min(self.speeds.values())

    def speed(self, region: BodyRegion | None) -> float:
        """z_dot_max for `region`; None (a whole-body point) gets the most restrictive speed."""
        if region is None:
            return self.most_restrictive
        return self.speeds[region]

    def to_json(self) -> dict:
        return {"name": self.name, "source": self.source,
                "speeds_m_per_s": {r.value: self.speeds[r] for r in BodyRegion},
                "filled": sorted(r.value for r in self.filled)}

    @classmethod
    def from_json(cls, data: dict, *, origin: str = "<data>") -> "SpeedPreset":
        try:
            speeds = {BodyRegion.parse(k): float(v) for k, v in data["speeds_m_per_s"].items()}
            return cls(name=str(data["name"]), speeds=speeds, source=str(data.get("source", "")),
                       filled=frozenset(BodyRegion.parse(r) for r in data.get("filled", [])))
        except KeyError as e:
            raise ValueError(f"{origin}: speed preset is missing the field {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise ValueError(f"{origin}: invalid speed preset: {e}") from None

    @classmethod
    def load(cls, path: Path | str) -> "SpeedPreset":
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise ValueError(f"cannot read speed preset {path}: {e}") from None
        return cls.from_json(data, origin=str(path))


def paper_preset() -> SpeedPreset:
    speeds: dict[BodyRegion, float] = {}
    for regions, mm_s in PAPER_TABLE_MM_S.values():
        for region in regions:
            speeds[region] = mm_s / 1000.0
    floor = min(speeds.values())
    filled = frozenset(r for r in BodyRegion if r not in speeds)
    for region in filled:
        speeds[region] = floor
    return SpeedPreset(
        name="paper", speeds=speeds, filled=filled,
        source="Bricher and Mueller (2025), Table velocity_body; regions it does not name get its "
               "most restrictive value")


def iso_preset(robot: iso15066.PflRobot | None = None,
               contact: iso15066.Contact = iso15066.Contact.QUASI_STATIC) -> SpeedPreset:
    """The ISO/TS 15066 formula speeds for `robot` (default: the authored iiwa with its tool)."""
    if robot is None:
        robot = iso15066.iiwa_pfl_robot()
    speeds = {r: iso15066.allowed_speed(robot, r, contact).speed for r in BodyRegion}
    return SpeedPreset(
        name="iso", speeds=speeds,
        source=f"ISO/TS 15066 Annex A, {contact.value} limits, v = min(F, pA)/sqrt(mu k), "
               f"M = {robot.moving_mass:.3f} kg, m_L = {robot.payload:.3f} kg, "
               f"A = {robot.contact_area:g} cm^2")


# Where the simulated preset lives, relative to the models package (`model_paths.models_dir()`).
SIMULATED_PRESET_PATH = Path("presets") / "simulated_speeds.json"


def simulated_preset_file() -> Path:
    return model_paths.models_dir() / SIMULATED_PRESET_PATH


def simulated_preset() -> SpeedPreset:
    """The preset that `sims/contact_forces.py` measured and wrote (`--write-preset`)."""
    path = simulated_preset_file()
    if not path.is_file():
        raise ValueError(f"the simulated speed preset {path} does not exist; run "
                         "`python sims/contact_forces.py --write-preset` to measure it")
    return SpeedPreset.load(path)


PRESET_NAMES = ("paper", "iso", "simulated")


def preset_by_name(name: str, robot: RobotSpec = IIWA7) -> SpeedPreset:
    """A named preset, or a preset JSON file when `name` ends in .json; `iso` is `robot`'s."""
    if name == "paper":
        return paper_preset()
    if name == "iso":
        return iso_preset(iso15066.pfl_robot(robot))
    if name == "simulated":
        return simulated_preset()
    if name.endswith(".json"):
        return SpeedPreset.load(name)
    raise ValueError(f"unknown speed preset {name!r}; expected one of {PRESET_NAMES} or a .json file")
