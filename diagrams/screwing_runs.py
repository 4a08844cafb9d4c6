"""Simulating one screwing run: build the Diagram, run it to the end of the cycle, collect the logs."""

from __future__ import annotations

import csv
import dataclasses
import math
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from hrsf_drake import ssm
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.body_slots import FAIL_SAFE, NO_LIMIT, SLOT_NAMES
from hrsf_drake.judge import JudgeReport
from hrsf_drake.human_motion import PHASES
from hrsf_drake.metrics import CycleTime, measure_cycle_time
from hrsf_drake.mutations import Mutation
from hrsf_drake.safety_methods import SafetyMethod
from hrsf_drake.systems.safety_monitor import MonitorState
from hrsf_drake.diagrams.approach_hrsf import describe_network_inference
from hrsf_drake.diagrams.judge import declared_reaction, judge_contact_events, judge_logged_run
from hrsf_drake.diagrams.ssm_terms import limiting_slot_terms
from hrsf_drake.diagrams.truth_monitors import TRUTH_HUMAN_POSITION, TRUTH_ROBOT_STATE
from hrsf_drake.diagrams.hrsf_screwing import (
    CONTACT_PEAKS, WORKER_POSITION, HrsfScrewingDiagram, StudySetup, Timing,
    build_hrsf_screwing_diagram)

# The simulation advances in chunks of this many seconds between checks for the cycle's end.
_CHUNK = 0.5


@dataclasses.dataclass
class ScrewingRun:
    method: SafetyMethod
    seed: int
    cycle: CycleTime | None  # None if the robot never left home
    finished: bool  # the path reached its end before max_time
    simulated_time: float
    wall_time: float
    timing: Timing
    protective_distance: float | None  # S_p far from the robot (m), for perception methods
    monitor: MonitorState
    # Logged signals, sampled every log period: name -> (times, values (k x N)).
    logs: dict[str, tuple[np.ndarray, np.ndarray]]
    # With a physical worker: per region, the ContactMonitor's peak force (N) and pressure (N/cm^2)
    # with their times (s, NaN if never touched).
    contact_peaks: dict[str, dict[str, float]] | None = None
    # With a physical worker: when the robot's collision stop tripped (s), or None.
    collision_stop_time: float | None = None
    # With a physical worker: every contact the ContactMonitor recorded, and its verdict
    # (hrsf_drake/contact_classes.py).
    contact_events: tuple | None = None
    contact_verdicts: list | None = None
    # The approach-independent judge's report on the run (hrsf_drake/judge.py).
    judge: JudgeReport | None = None
    # s spent replaying the truth blocks after the loop (0 where they ran in it; not in wall_time).
    replay_wall_time: float = 0.0
    # A network approach's "<backend> inference, <renderer> renderer" (None for the others): the
    # GL and VTK images differ slightly, and so may the results.
    network_inference: str | None = None
    # The workers' positions (the human plant's q; a physical worker's instance q), (times, values
    # (k x N)) at the judge's period, for a replay in a browser (diagrams/replay.py).
    worker_positions: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def realtime_factor(self) -> float:
        return self.simulated_time / self.wall_time if self.wall_time > 0 else math.inf

    def table(self) -> dict[str, np.ndarray]:
        """The run's log as columns on the robot state's time base (the paper's columns first)."""
        times, state = self.logs["iiwa_state"]
        columns = {"time": times}
        n = len(state) // 2  # the robot's [q; v]
        for i in range(n):
            columns[f"q{i + 1}"] = state[i]
        for i in range(n):
            columns[f"q{i + 1}d"] = state[n + i]

        def column(name, row=0, default=np.nan):
            if name not in self.logs:
                return np.full(len(times), default)
            t, values = self.logs[name]
            return np.interp(times, t, values[row]) if len(t) else np.full(len(times), default)

        columns["separation_distance"] = column("min_separation")
        columns["true_separation"] = np.min(self.logs["true_distance"][1], axis=0)
        columns["speed_cap"] = column("speed_cap")
        columns["commanded_speed"] = column("commanded_speed")
        columns["robot_speed"] = column("robot_speed")
        columns["path_s"] = column("path_state", 0)
        columns["path_sdot"] = column("path_state", 1)
        columns["limiting_slot"] = column("limiting_slot", default=NO_LIMIT)
        columns["fail_safe"] = column("fail_safe", default=0)
        columns["phase"] = column("phase")
        # The six S_p terms and S_p of the limiting (or closest) slot.
        columns.update(limiting_slot_terms(self.logs, times))
        return columns


def limiting_region_name(slot: float) -> str:
    if not math.isfinite(slot) or slot == NO_LIMIT:
        return "none"
    if slot == FAIL_SAFE:
        return "fail_safe"
    return SLOT_NAMES[int(slot)]


def dominant_term_name(index: float) -> str:
    """The S_p term an index of `ssm.TERM_NAMES` names ("" for NaN: nobody, or no trusted frame)."""
    return ssm.TERM_NAMES[int(index)] if math.isfinite(index) else ""


def phase_name(phase: float) -> str:
    return PHASES[int(phase)] if math.isfinite(phase) and 0 <= phase < len(PHASES) else ""


def simulate_screwing(setup: StudySetup, method: SafetyMethod, seed: int, *,
                      bypass_limiter: bool = False,
                      parts: HrsfScrewingDiagram | None = None,
                      mutation: Mutation | None = None) -> ScrewingRun:
    """Runs one screwing cycle with `method` and the worker drawn from `seed`, until the robot is
    back home (plus the settle time) or the scenario's max_time.

    `parts` (a Diagram of `method` built earlier) is reused with a new Context: building a Diagram
    costs time, and pydrake never frees one that holds Python systems.
    """
    scenario = setup.scenario
    if parts is None:
        parts = build_hrsf_screwing_diagram(setup, method, seed, bypass_limiter=bypass_limiter,
                                            mutation=mutation)
    elif parts.method != method:
        raise ValueError(f"the Diagram given is for {parts.method.name}, not {method.name}")
    # The run's worker is `setup`'s (a Diagram of the same structure may serve several).
    simulator = Simulator(parts.diagram, parts.new_context(seed, setup.path.home,
                                                           human=scenario.human))
    context = simulator.get_mutable_context()
    simulator.set_target_realtime_rate(scenario.simulation.target_realtime_rate)
    diagram = parts.diagram

    def read(name: str):
        """An exported output (`<block>.<signal>`) in this run's Context, None if not exported."""
        return diagram.GetOutputPort(name).Eval(context) if diagram.HasOutputPort(name) else None

    physical = diagram.HasOutputPort("collision_stop.stop")
    start = time.perf_counter()
    simulator.Initialize()
    t = 0.0
    finished = False
    stopped_since = None
    while t < scenario.simulation.max_time:
        t = min(t + _CHUNK, scenario.simulation.max_time)
        simulator.AdvanceTo(t)
        if read("time_scaler.finished")[0] > 0.5:
            finished = True
            break
        if physical and read("collision_stop.stop")[0] > 0.5:
            # A collision stop ends the cycle; a second more records the contact's aftermath.
            stopped_since = t if stopped_since is None else stopped_since
            if t - stopped_since >= 1.0:
                break
    if finished:
        t += scenario.simulation.settle_time
        simulator.AdvanceTo(t)
    wall = time.perf_counter() - start
    logs = {}
    for name, sink in parts.logs.items():
        log = sink.FindLog(context)
        logs[name] = (log.sample_times().copy(), log.data().copy())
    times, state = logs["iiwa_state"]
    n = parts.robot.plant.num_positions(parts.robot.model.robot)
    try:
        cycle = measure_cycle_time(times, state[:n], setup.path.home)
    except ValueError:
        cycle = None
    replay_wall = 0.0
    worker_positions = None
    if parts.truth_replay is not None:
        replayed = parts.truth_replay.replay(logs, t)
        # Its input, not a result: out of the logs (the workers' positions kept for a replay).
        del logs[TRUTH_ROBOT_STATE]
        worker_positions = logs.pop(TRUTH_HUMAN_POSITION)
        logs.update(replayed.logs)
        monitor, replay_wall = replayed.report, replayed.wall_time
    else:
        monitor = read("safety_monitor.report")
        worker_positions = logs.pop(WORKER_POSITION, None)  # a physical worker's
    s_p = None
    if parts.ssm_parameters is not None:
        s_p = parts.ssm_parameters.terms(math.inf).total
    contact_peaks = None
    stop_time = None
    events = verdicts = None
    if physical:
        events = read("contact_monitor.contact_events")
        verdicts = judge_contact_events(events, setup.preset, scenario, end_time=t)
        value = read("collision_stop.stop_time")[0]
        stop_time = None if math.isnan(value) else float(value)
        values = {name: read(f"contact_monitor.{name}") for name in CONTACT_PEAKS}
        contact_peaks = {region.value: {name: float(values[name][i]) for name in values}
                         for i, region in enumerate(BodyRegion)}
    return ScrewingRun(method=method, seed=seed, cycle=cycle, finished=finished,
                       simulated_time=t, wall_time=wall, timing=parts.timing,
                       protective_distance=s_p, monitor=monitor, logs=logs,
                       contact_peaks=contact_peaks, collision_stop_time=stop_time,
                       contact_events=events, contact_verdicts=verdicts,
                       replay_wall_time=replay_wall, worker_positions=worker_positions,
                       judge=judge_logged_run(logs, scenario, setup.preset,
                                              declared_reaction(method, scenario),
                                              contact_verdicts=verdicts),
                       network_inference=describe_network_inference(parts.systems))


def write_run_csv(run_: ScrewingRun, path) -> Path:
    """Writes a run's log (`ScrewingRun.table()`) as CSV, with the limiting region and the phase
    by name."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = run_.table()
    names = list(columns)
    names.insert(names.index("limiting_slot"), "limiting_region")
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow([n for n in names if n != "limiting_slot"])
        for i in range(len(columns["time"])):
            row = []
            for name in names:
                if name == "limiting_slot":
                    continue
                if name == "limiting_region":
                    row.append(limiting_region_name(columns["limiting_slot"][i]))
                elif name == "phase":
                    row.append(phase_name(columns["phase"][i]))
                elif name == "term_dominant":
                    row.append(dominant_term_name(columns[name][i]))
                else:
                    row.append(f"{columns[name][i]:.6g}")
            writer.writerow(row)
    return path
