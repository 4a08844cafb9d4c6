"""The paper's tables beside this project's measurements (`sims/paper_tables.py`).

Each table is a `Table`: the paper's label, which columns are measured (the measurement file and
the command that wrote it, `Source`) and which are the paper's (the .tex label and lines of
`sims/results/paper_reference.yaml`), and its rows. This module reads the measurement files,
checks them (a missing or malformed file is a `MeasurementError` that names it) and builds the
tables of latency (sep_distance), the body-part speeds (velocity_body) and the cycle times
(cycle); `paper_tables_accuracy` and `paper_tables_contact` build the accuracy and contact-force
tables. Every derived number comes from the function the project computes it with (S_h from
`ssm.human_contribution`, the ISO speeds from `speed_presets.iso_preset`).

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path

from hrsf_drake import ssm
from hrsf_drake.config_loading import read_yaml
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.perception.methods import PAPER_METHODS, PAPER_PRESETS, Method
from hrsf_drake.speed_presets import PAPER_TABLE_MM_S, SpeedPreset

PAPER_SECTIONS = ("sep_distance", "overall_prediction_error_estimation", "velocity_body",
                  "force_determination", "cycle", "appendix")
PAPER_FILE = "hrsf_paper.tex"


class MeasurementError(ValueError):
    """A measurement or reference file that is missing or malformed; the message names the file."""


@dataclasses.dataclass(frozen=True)
class Source:
    """Where a table's measured columns come from."""

    path: Path
    command: str  # the command that wrote the file
    about: str = ""  # what the file's own fields say it is

    def describe(self) -> str:
        path = Path(self.path).resolve()
        shown = path.relative_to(Path.cwd()) if path.is_relative_to(Path.cwd()) else path
        text = f"`{shown}`, written by `{self.command}`"
        return f"{text} ({self.about})" if self.about else text


def read_json(path: str | Path) -> dict:
    """The JSON object in `path`; MeasurementError (naming `path`) if it is missing or malformed."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as e:
        raise MeasurementError(f"{path}: cannot read the measurement file: {e.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise MeasurementError(f"{path}: not valid JSON: {e}") from None
    if not isinstance(data, dict):
        raise MeasurementError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def field(data, path: Path, *keys, kind=dict, prefix: str = ""):
    """`data[keys[0]][keys[1]]...`, checked to be a `kind` (a number: `float`);
    MeasurementError naming the file and the field (after `prefix`) otherwise."""
    value = data
    for i, key in enumerate(keys):
        if not isinstance(value, dict) or key not in value:
            where = prefix + ".".join(str(k) for k in keys[:i + 1])
            raise MeasurementError(f"{path}: missing field {where}")
        value = value[key]
    where = prefix + ".".join(str(k) for k in keys)
    if kind is float:
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not number or not math.isfinite(value):
            raise MeasurementError(f"{path}: {where}: expected a finite number, got {value!r}")
        return float(value)
    if not isinstance(value, kind):
        raise MeasurementError(f"{path}: {where}: expected {kind.__name__}, got {value!r}")
    return value


def load_paper_reference(path: str | Path) -> dict:
    """The paper's numbers (`sims/results/paper_reference.yaml`, yaml.safe_load), every section
    present with its `source` (label and lines) and every field the tables read."""
    path = Path(path)
    data = read_yaml(path, "the paper's reference", MeasurementError)
    sections = [(section,) for section in PAPER_SECTIONS if section != "appendix"]
    sections += [("appendix", name) for name in field(data, path, "appendix")]
    for keys in sections:
        field(data, path, *keys, "source", "label", kind=str)
        lines = field(data, path, *keys, "source", "lines", kind=list)
        if len(lines) != 2 or not all(isinstance(n, int) for n in lines):
            raise MeasurementError(f"{path}: {'.'.join(keys)}.source.lines: expected [first, last]")
    for method in PAPER_METHODS:
        field(data, path, "sep_distance", "s_h_mm", method.value, kind=float)
    for name, row in field(data, path, "cycle", "t_cycle_s").items():
        for key, kind in (("title", str), ("mean", float), ("std", float)):
            field(row, path, key, kind=kind, prefix=f"cycle.t_cycle_s.{name}.")
    force = field(data, path, "force_determination")
    for key in ("setup", "measured_points"):
        field(force, path, key, kind=str, prefix="force_determination.")
    for key in ("force_thresholds_n", "pressure_thresholds_n_per_cm2"):
        for i, line in enumerate(field(force, path, key, kind=list, prefix="force_determination.")):
            where = f"force_determination.{key}[{i}]."
            field(line, path, "value", kind=float, prefix=where)
            field(line, path, "colour", kind=str, prefix=where)
            for region in field(line, path, "regions", kind=list, prefix=where):
                _parse(path, where + "regions", BodyRegion.parse, region)
    for name, spec in data["appendix"].items():
        where = f"appendix.{name}."
        field(spec, path, "caption", kind=str, prefix=where)
        field(spec, path, "postures", kind=list, prefix=where)
        for method in field(spec, path, "methods", kind=list, prefix=where):
            _parse(path, where + "methods", Method.parse, method)
    return data


def _parse(path: Path, where: str, parse, text):
    try:
        return parse(text)
    except ValueError as e:
        raise MeasurementError(f"{path}: {where}: {e}") from None


def paper_source(section: dict) -> str:
    """'`hrsf_paper.tex` tab:x, lines a-b' for a section of the paper's reference."""
    first, last = section["source"]["lines"]
    return f"`{PAPER_FILE}` {section['source']['label']}, lines {first}-{last}"


@dataclasses.dataclass
class Table:
    """One table of the output, with what is measured and what is the paper's."""

    label: str  # the paper's label (tab:..., fig:...)
    title: str
    measured: str  # the measured columns and their Source
    paper: str  # the paper's columns and where they are
    header: list[str]
    rows: list[list[str]]
    notes: list[str] = dataclasses.field(default_factory=list)

    def markdown(self) -> str:
        lines = [f"## {self.title} ({self.label})", "", f"- Measured: {self.measured}",
                 f"- Paper: {self.paper}", *[f"- {note}" for note in self.notes], "",
                 "| " + " | ".join(self.header) + " |", "|" + "---|" * len(self.header)]
        lines += ["| " + " | ".join(row) + " |" for row in self.rows]
        return "\n".join(lines) + "\n"


def fmt(value: float | None, digits: int = 0, scale: float = 1.0) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value * scale:.{digits}f}"


def relative(measured: float | None, paper: float | None) -> str:
    """The prediction error (measured - paper) / paper, in percent."""
    if measured is None or paper is None or paper == 0:
        return "—"
    return f"{100 * (measured - paper) / paper:+.1f} %"


# --- sep_distance: t_Lat-Max and S_h ---

def latency_source(path: Path, data: dict) -> Source:
    settings = (f"{fmt(field(data, path, 'sim_time', kind=float), 0)} s of simulated camera frames "
                f"per method, seed {data.get('seed')}, {data.get('threads')} threads, "
                f"{data.get('machine', '?')}")
    return Source(path, data.get("command", "python sims/perception_latency.py --out DIR"),
                  settings)


def sep_distance_table(path: Path, paper: dict) -> Table:
    """t_Lat-Max (measured, `sims/perception_latency.py`) and S_h = v_h t_Lat-Max
    (`ssm.human_contribution`) beside the paper's."""
    data = read_json(path)
    section = paper["sep_distance"]
    rows = []
    for method in PAPER_METHODS:
        latency = field(data, path, "methods", method.value, "latency_max", kind=float)
        paper_latency = PAPER_PRESETS[method].max_latency
        rows.append([method.title, fmt(latency, 0, 1e3),
                     fmt(ssm.human_contribution(latency), 0, 1e3),
                     fmt(paper_latency, 0, 1e3), str(section["s_h_mm"][method.value]),
                     fmt(ssm.human_contribution(paper_latency), 0, 1e3),
                     relative(latency, paper_latency)])
    return Table(
        "tab:sep_distance", "Latency contribution to the separation distance",
        f"t_Lat-Max and S_h (S_h = `ssm.human_contribution(t_Lat-Max)`, v_h = 1.6 m/s), from "
        f"{latency_source(path, data).describe()}",
        f"t_Lat-Max (`hrsf_drake.perception.methods.PAPER_PRESETS`) and S_h as printed, "
        f"{paper_source(section)}; 'S_h of the paper's t_Lat-Max' is this project's formula on "
        "the paper's latency (a check of the formula, not a measurement)",
        ["method", "measured t_Lat-Max (ms)", "measured S_h (mm)", "paper t_Lat-Max (ms)",
         "paper S_h (mm)", "S_h of the paper's t_Lat-Max (mm)",
         "t_Lat-Max: (measured - paper) / paper"],
        rows,
        ["The measured latency is this project's networks on 2 CPU threads in a simulated camera "
         "loop (t_Cap and t_Adj included); the paper's is its GPU machine."])


# --- velocity_body: z_dot_max per body part ---

def velocity_body_table(path: Path, paper: dict, iso: SpeedPreset) -> Table:
    """The paper's z_dot_max per body part beside the contact study's simulated speeds (measured,
    `models/presets/simulated_speeds.json`) and the ISO/TS 15066 formula speeds (`iso`)."""
    try:
        simulated = SpeedPreset.load(path)
    except ValueError as e:
        raise MeasurementError(str(e) if str(path) in str(e) else f"{path}: {e}") from None

    def cells(regions) -> list[str]:
        return [" / ".join(fmt(preset.speed(r), 0, 1e3) for r in regions)
                for preset in (simulated, iso)]

    rows, named = [], set()
    for body_part, (regions, mm_s) in PAPER_TABLE_MM_S.items():
        named |= set(regions)
        rows.append([body_part, fmt(mm_s), ", ".join(r.value for r in regions), *cells(regions)])
    for region in BodyRegion:
        if region not in named:
            rows.append([f"({region.title})", "not named", region.value, *cells([region])])
    source = Source(path, "python sims/contact_forces.py --write-preset",
                    simulated.source)
    return Table(
        "tab:velocity_body", "Body-part-specific maximum Cartesian robot speed z_dot_max (mm/s)",
        f"the simulated speed per region, {source.describe()}",
        f"z_dot_max as printed (`hrsf_drake.speed_presets.PAPER_TABLE_MM_S`), "
        f"{paper_source(paper['velocity_body'])}; the ISO formula column is computed, not "
        f"measured: {iso.source}",
        ["body part (paper)", "paper z_dot_max", "regions", "simulated (contact study)",
         "ISO/TS 15066 formula"],
        rows,
        ["A row of several regions lists one speed per region, in the order of 'regions'. "
         "Regions the paper does not name get its most restrictive value (50 mm/s) in the "
         "project's `paper` preset."])


# --- cycle: t_Cycle per method ---

def cycle_source(path: Path, data: dict, runs: int) -> Source:
    scenario = data.get("scenario", "?")
    command = data.get("command", f"python sims/screwing.py --scenario_name {scenario} "
                                  f"--repetitions {runs} --out DIR")
    return Source(path, command, data.get("about", f"the summary.json of scenario {scenario!r}"))


def cycle_table(path: Path, paper: dict, paper_key: Callable[[str], str | None]) -> Table:
    """The measured cycle time (mean ± std over the runs) of every approach of a screwing study's
    summary.json beside the paper's Table cycle, the prediction error (measured - paper) / paper
    and the ratio to the run without a worker (`human_absent`), if the summary has it.
    `paper_key(method)`: the key of the paper's row for an approach's name, or None."""
    data = read_json(path)
    methods = field(data, path, "methods", kind=list)
    if not methods:
        raise MeasurementError(f"{path}: methods: empty")
    measured = []
    for i, m in enumerate(methods):
        where = f"methods[{i}]."
        name = field(m, path, "method", kind=str, prefix=where)
        measured.append((name, m.get("title", name),
                         field(m, path, "cycle_time_mean_s", kind=float, prefix=where),
                         field(m, path, "cycle_time_std_s", kind=float, prefix=where),
                         len(m.get("cycle_times_s", [])), m.get("complete", True)))
    absent = next((mean for name, _, mean, *_ in measured if name == "human_absent"), None)
    reference = paper["cycle"]["t_cycle_s"]
    rows = []
    for name, title, mean, std, n, complete in measured:
        key = paper_key(name)
        row = reference.get(key) if key else None
        rows.append([
            title, name, f"{mean:.2f} ± {std:.2f}" + ("" if complete else " (incomplete)"),
            str(n) if n else "—",
            f"{row['mean']:.2f} ± {row['std']:.2f} ({row['title']})" if row else "no paper row",
            relative(mean, row["mean"]) if row else "—",
            f"{mean / absent:.3f}" if absent else "—"])
    runs = max((n for *_, n, _ in measured), default=0)
    return Table(
        "tab:cycle", "Cycle time of the screwing task, t_Cycle (s)",
        f"t_Cycle mean ± std over the runs, {cycle_source(path, data, runs).describe()}",
        f"t_Cycle mean ± std as printed, {paper_source(paper['cycle'])} (10 repetitions per "
        "method on the real cell)",
        ["approach", "name", "measured t_Cycle (s)", "runs", "paper t_Cycle (s)",
         "(measured - paper) / paper", "measured / human_absent"],
        rows,
        ["An oracle approach stands for its perception method (ground truth with the method's "
         "latency and error); the paper's row is that method's.",
         "`human_absent` is the same cell without a worker, at full speed: the physical limit."
         if absent else "The summary has no `human_absent` run, so no ratio to it."])
