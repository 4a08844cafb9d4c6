"""A campaign's episode table: one flat row per episode, kept as Parquet part files.

Each finished task of a campaign writes its rows as one part file under `<campaign>/episodes/`
(written to a temporary name and renamed, so that a killed run leaves no half file); the table is
the union of the parts, read as a pyarrow dataset. A key that appears more than once (an episode that
failed and was rerun with `--retry_failed`) counts by its latest row. Every column is flat, with one
fixed type (`SCHEMA`), so that an error row (most values null) and a full row share the schema.
"""

from __future__ import annotations

import os
import time
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from hrsf_drake.judge import COUNTS as JUDGE_COUNTS
from hrsf_drake.human_motion import PHASES

EPISODES_DIR = "episodes"

SCHEMA = pa.schema(
    [("key", pa.string()), ("approach", pa.string()), ("scenario_name", pa.string()),
     ("variant", pa.string()), ("sweep", pa.string()), ("member", pa.string()),
     ("worker", pa.string()), ("seed", pa.int64()), ("stature_m", pa.float64()),
     ("walking_speed_m_per_s", pa.float64()), ("sitting", pa.bool_()),
     ("scenario_text", pa.string()),
     ("cycle_time_s", pa.float64()), ("finished", pa.bool_()), ("returned_home", pa.bool_()),
     # The loop's wall time, the truth blocks' replay after it (diagrams/truth_monitors.py; 0 where
     # they ran in the loop) and the whole episode's CPU time (loop, replay, judge, row).
     ("simulated_time_s", pa.float64()), ("wall_time_s", pa.float64()),
     ("replay_time_s", pa.float64()), ("cpu_time_s", pa.float64())]
    + [(f"judge_{name}", pa.int64()) for name in JUDGE_COUNTS]
    + [("judge_min_margin_m", pa.float64()), ("judge_min_margin_time_s", pa.float64()),
       ("judge_min_margin_region", pa.string()), ("judge_samples", pa.int64()),
       ("monitor_violations", pa.int64()), ("min_true_separation_m", pa.float64()),
       ("full_speed_share", pa.float64())]
    + [(f"full_speed_share_{phase}", pa.float64()) for phase in PHASES]
    + [("error", pa.string()), ("rerun", pa.string()), ("worker_pid", pa.int64()),
       ("recorded_at", pa.float64())])
COLUMNS = tuple(SCHEMA.names)


def write_part(directory: str | Path, rows: list[dict]) -> Path | None:
    """Writes `rows` (dicts with the columns of SCHEMA; missing ones null) as a new part file."""
    if not rows:
        return None
    directory = Path(directory) / EPISODES_DIR
    directory.mkdir(parents=True, exist_ok=True)
    now = time.time()
    data = {name: [row.get(name) for row in rows] for name in COLUMNS}
    data["recorded_at"] = [row.get("recorded_at") or now for row in rows]
    unknown = sorted({k for row in rows for k in row} - set(COLUMNS))
    if unknown:
        raise ValueError(f"rows: columns {unknown} are not in the episode table's schema")
    table = pa.table(data, schema=SCHEMA)
    name = f"part-{int(now * 1000):013d}-{uuid.uuid4().hex[:8]}.parquet"
    tmp = directory / f".{name}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, directory / name)
    return directory / name


def read_rows(directory: str | Path) -> list[dict]:
    """Every episode's latest row (a list of dicts), in key order; [] for a campaign not begun."""
    parts = sorted((Path(directory) / EPISODES_DIR).glob("part-*.parquet"))
    if not parts:
        return []
    table = pa.concat_tables([pq.read_table(p, schema=SCHEMA) for p in parts])
    latest: dict[str, dict] = {}
    for row in table.to_pylist():
        old = latest.get(row["key"])
        if old is None or row["recorded_at"] >= old["recorded_at"]:
            latest[row["key"]] = row
    return [latest[k] for k in sorted(latest)]


def read_table(directory: str | Path) -> pa.Table:
    """The episode table (latest row per key) as a pyarrow Table."""
    return pa.Table.from_pylist(read_rows(directory), schema=SCHEMA)
