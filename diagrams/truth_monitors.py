"""The ground truth beside the loop: the SafetyMonitor and the judge's recorder, in the loop's Diagram or
replayed after the run.

Both blocks read only the true scene (a SceneGraph QueryObject) and the robot's true state; nothing
of the loop reads them. CLARIFICATIONS allow the judge to run after the run from logged data at
<= 5 ms, so with a kinematic worker the loop logs only the robot's true state and the workers'
positions at the judge's period (C++ loggers), and `TruthReplay` plays that log through the same
two blocks in a Diagram of their own: the robot and the workers posed from the log in a SceneGraph,
no dynamics. The blocks see the same inputs at the same sample times as in the loop, so their logs
and the monitor's report are those the loop would have given (a test compares the two). With a
physical worker (contacts simulated) the blocks stay in the loop: the worker is part of the
robot's plant.
"""

from __future__ import annotations

import dataclasses
import time

from pydrake.geometry import Role, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, VectorLogSink
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from hrsf_drake.cell_model import add_robot_and_cell
from hrsf_drake.bounding_capsules import geometry_bound
from hrsf_drake.mannequin import add_mannequin, region_geometries, worker_model_name
from hrsf_drake.scene_geometry import instance_geometries
from hrsf_drake.systems.judge_recorder import JudgeRecorder
from hrsf_drake.systems.log_playback import LogPlayback
from hrsf_drake.systems.safety_monitor import DangerModel, SafetyMonitor

JUDGE_LOG = "judge_sample"
# What the loop logs at the judge's period for a replay.
TRUTH_ROBOT_STATE = "truth_robot_state"
TRUTH_HUMAN_POSITION = "truth_human_position"


@dataclasses.dataclass(frozen=True)
class TruthGeometries:
    """The robot's and the workers' proximity geometries of one SceneGraph, as the two blocks
    take them."""

    robot_ids: list
    human_regions: dict  # GeometryId -> BodyRegion
    bounds: dict  # GeometryId -> its bounding sphere and capsule (bounding_capsules.GeometryBound)


def truth_geometries(scene_graph: SceneGraph, robot_plant, robot_instance, human_plant,
                     human_instances) -> TruthGeometries:
    inspector = scene_graph.model_inspector()
    robot_ids = instance_geometries(robot_plant, inspector, robot_instance, Role.kProximity)
    human_regions = {g: r for h in human_instances
                     for g, r in region_geometries(human_plant, inspector, h,
                                                   Role.kProximity).items()}
    bounds = {g: geometry_bound(inspector.GetShape(g)) for g in [*robot_ids, *human_regions]}
    return TruthGeometries(robot_ids, human_regions, bounds)


def add_truth_monitors(builder: DiagramBuilder, *, setup, danger: DangerModel,
                       geometries: TruthGeometries, query_port: OutputPort,
                       robot_state_port: OutputPort) -> tuple[SafetyMonitor, dict]:
    """Adds the SafetyMonitor (with the danger model of the approach's own promise) and the
    JudgeRecorder on the scene of `query_port` and the robot's true state, and their logs: the
    recorder's sample at the judge's period, the monitor's true distances and robot speed at the
    log period. Returns the monitor and the logs by name."""
    scenario = setup.scenario
    blocks = dict(robot_model=setup.robot_model, spheres=setup.spheres,
                  robot_geometries=geometries.robot_ids,
                  human_geometries=geometries.human_regions, geometry_bounds=geometries.bounds,
                  pair_distance=scenario.monitor.pair_distance)
    monitor = builder.AddNamedSystem("safety_monitor", SafetyMonitor(
        **blocks, preset=setup.preset, danger=danger, period=scenario.monitor.period,
        speed_tolerance=scenario.monitor.speed_tolerance))
    recorder = builder.AddNamedSystem("judge_recorder", JudgeRecorder(
        **blocks, period=scenario.judge.period))
    for block in (monitor, recorder):
        builder.Connect(query_port, block.GetInputPort("query_object"))
        builder.Connect(robot_state_port, block.GetInputPort("robot_state"))
    # The monitor reads the recorder's distances and speed (the same search) instead of its own.
    builder.Connect(recorder.GetOutputPort("judge_sample"), monitor.GetInputPort("judge_sample"))
    log_period = scenario.simulation.log_period
    logs = {JUDGE_LOG: LogVectorOutput(recorder.GetOutputPort("judge_sample"), builder,
                                       scenario.judge.period),
            "true_distance": LogVectorOutput(monitor.GetOutputPort("true_distance"), builder,
                                             log_period),
            "robot_speed": LogVectorOutput(monitor.GetOutputPort("robot_speed"), builder,
                                           log_period)}
    return monitor, logs


def add_truth_logs(builder: DiagramBuilder, *, setup, robot_state_port: OutputPort,
                   human_position_port: OutputPort) -> dict[str, VectorLogSink]:
    """The loop's side of a replay: the robot's true state and the workers' positions (the human
    plant's q) logged at the judge's period."""
    period = setup.scenario.judge.period
    return {TRUTH_ROBOT_STATE: LogVectorOutput(robot_state_port, builder, period),
            TRUTH_HUMAN_POSITION: LogVectorOutput(human_position_port, builder, period)}


@dataclasses.dataclass
class ReplayResult:
    logs: dict  # name -> (times, values), as the loop's logs
    report: object  # the SafetyMonitor's MonitorState at the end
    wall_time: float  # s


class TruthReplay:
    """The two blocks' own Diagram, built once and replayed with a new Context for each run."""

    def __init__(self, setup, danger: DangerModel, worker_count: int):
        scenario = setup.scenario
        builder = DiagramBuilder()
        scene_graph = builder.AddSystem(SceneGraph())
        # Plants outside the Diagram, for their geometry only: posed by the log.
        plant = MultibodyPlant(0.0)
        plant.RegisterAsSourceForSceneGraph(scene_graph)
        model = add_robot_and_cell(plant, scenario.cell, scenario.robot.spec)
        plant.Finalize()
        human_plant = MultibodyPlant(0.0)
        human_plant.RegisterAsSourceForSceneGraph(scene_graph)
        humans = [add_mannequin(human_plant, scene_graph, model_name=worker_model_name(i),
                                stature=setup.mannequin.stature)  # the loop's worker's body
                  for i in range(worker_count)]
        human_plant.Finalize()
        n = plant.num_positions(model.robot)
        self._robot_log = builder.AddNamedSystem("robot_state_log", LogPlayback(2 * n))
        self._human_log = builder.AddNamedSystem("human_position_log",
                                                 LogPlayback(human_plant.num_positions()))
        split = builder.AddSystem(Demultiplexer([n, n]))
        builder.Connect(self._robot_log.get_output_port(), split.get_input_port())
        for source_plant, positions in ((plant, split.get_output_port(0)),
                                        (human_plant, self._human_log.get_output_port())):
            to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(source_plant))
            builder.Connect(positions, to_pose.get_input_port())
            builder.Connect(to_pose.get_output_port(),
                            scene_graph.get_source_pose_port(source_plant.get_source_id()))
        self.geometries = truth_geometries(scene_graph, plant, model.robot, human_plant, humans)
        self.monitor, self._logs = add_truth_monitors(
            builder, setup=setup, danger=danger, geometries=self.geometries,
            query_port=scene_graph.get_query_output_port(),
            robot_state_port=self._robot_log.get_output_port())
        self._diagram = builder.Build()
        self._diagram.set_name("truth_replay")
        # Kept alive with the Diagram (the position-to-pose blocks refer to them).
        self._plants = (plant, human_plant)

    def replay(self, logs: dict, end_time: float) -> ReplayResult:
        """Plays the loop's truth logs (`add_truth_logs`) from 0 to `end_time` (s)."""
        start = time.perf_counter()
        context = self._diagram.CreateDefaultContext()
        for playback, name in ((self._robot_log, TRUTH_ROBOT_STATE),
                               (self._human_log, TRUTH_HUMAN_POSITION)):
            playback.set_log(playback.GetMyMutableContextFromRoot(context), *logs[name])
        simulator = Simulator(self._diagram, context)
        simulator.Initialize()
        simulator.AdvanceTo(end_time)
        out = {}
        for name, sink in self._logs.items():
            log = sink.FindLog(context)
            out[name] = (log.sample_times().copy(), log.data().copy())
        report = self.monitor.GetOutputPort("report").Eval(
            self.monitor.GetMyContextFromRoot(context))
        return ReplayResult(out, report, time.perf_counter() - start)
