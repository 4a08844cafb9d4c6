"""The HRSF screwing Diagram: the robot, the worker, a safety approach, and the monitors beside it.

    HumanMotion ──q_human──▶ MultibodyPositionToGeometryPose ──▶ SceneGraph ◀── plant (iiwa + cell)
         │                                                           │              │ state
         │                            ┌──────── robot_state_delay (T_r) ◀───────────┤
         │                            ▼                                             │
         ├────────────▶ perception ◀── ProtectiveHull                                │
         │                 │ body points   │ hull                                    │
         │          PresenceTracker        │                                         │
         │                 ▼               ▼                                         │
         │              SeparationMonitor ──violation──▶ VelocityLimiter             │
         │                                                   │ speed_cap             │
         └─▶ LaserScanner (baseline, instead) ──────────────▶┤                       │
                                          no_safety: constant▶┤                      │
                                                              ▼                      │
                               plc_delay (t_Adj) ──▶ TrajectoryTimeScaler ──▶ iiwa_controller
    SafetyMonitor, JudgeRecorder (query_object, true robot state), loggers: beside the loop, never
    feeding it.

One builder for every safety approach, so that each runs in the same Diagram and scenario.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, Role, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, Demultiplexer, DiscreteTimeDelay, LogVectorOutput,
    VectorLogSink)

from hrsf_drake.adversary_scripts import worker_scripts
from hrsf_drake.mutations import NO_MUTATION, Mutation
from hrsf_drake.mannequin import add_mannequin, worker_model_name
from hrsf_drake.physical_mannequin import PhysicalMannequin, add_physical_mannequin
from hrsf_drake.presence import MonitoredArea
from hrsf_drake.safety_methods import SafetyMethod
from hrsf_drake.scenario import Scenario
from hrsf_drake.scene_geometry import instance_geometries
from hrsf_drake.timing import Timing
from hrsf_drake.diagrams.approach_base import Approach, ApproachInputs
from hrsf_drake.diagrams.approaches import approach_of
from hrsf_drake.diagrams.cell_coverage import check_diagram_coverage
from hrsf_drake.diagrams.study_setup import (  # noqa: F401 (re-exported for the callers)
    StudySetup, method_preset, prepare_study)
from hrsf_drake.diagrams.workers import Workers, add_kinematic_workers
from hrsf_drake.diagrams.robot_station import (
    JointController, RobotPlant, add_joint_controller, add_robot_plant)
from hrsf_drake.diagrams.physical_worker import (
    add_collision_reaction, add_contact_monitor, add_physical_worker)
from hrsf_drake.systems.human_motion import HumanMotion
from hrsf_drake.systems.protective_hull import ProtectiveHull
from hrsf_drake.systems.safety_monitor import DangerModel, SafetyMonitor
from hrsf_drake.diagrams.truth_monitors import (
    TruthReplay, add_truth_logs, add_truth_monitors, truth_geometries)
from hrsf_drake.systems.separation_monitor import SsmParameters
from hrsf_drake.systems.trajectory_time_scaler import TrajectoryTimeScaler

# The contact monitor's peak outputs a run reads (per body region).
CONTACT_PEAKS = ("peak_force", "peak_force_time", "peak_pressure", "peak_pressure_time")
# With a physical worker: its positions (the mannequin instance's q), logged for a replay.
WORKER_POSITION = "worker_position"


@dataclasses.dataclass
class HrsfScrewingDiagram:
    """One safety approach's Diagram; each run of it gets its own Context (`new_context`)."""

    diagram: Diagram
    method: SafetyMethod
    scenario: Scenario
    robot: RobotPlant
    control: JointController
    human_plant: MultibodyPlant
    human_motion: HumanMotion
    scaler: TrajectoryTimeScaler
    safety_monitor: SafetyMonitor | None  # None where the truth is replayed after the run
    timing: Timing
    ssm_parameters: SsmParameters | None
    logs: dict[str, VectorLogSink]
    systems: dict[str, object]
    approach: Approach  # the registry's entry that built the safety approach
    seeded: list = dataclasses.field(default_factory=list)  # systems with a per-run seed
    physical: PhysicalMannequin | None = None  # the worker in the robot's plant, if physical
    workers: Workers | None = None  # the kinematic workers (None with a physical one)
    # The SafetyMonitor and the judge's recorder replayed after the run, where they are not in the
    # loop (diagrams/truth_monitors.py).
    truth_replay: TruthReplay | None = None

    def new_context(self, seed: int, home: np.ndarray, human=None):
        """A Context for one run: the worker and the perception's errors drawn from `seed`, the
        robot at `home`. `human` (a HumanConfig; by default the Diagram's own) gives the run a
        scripted worker of other parameters (walking speed, spots, timing) in the same Diagram; it
        must have the Diagram's adversary, worker kind and stature (they are built in)."""
        human = self.approach.run_human(self.scenario.human if human is None else human)
        own = self.scenario.human
        for name in ("adversary", "physical", "stature"):
            if getattr(human, name, None) != getattr(own, name, None):
                raise ValueError(f"human.{name}: the Diagram was built with {getattr(own, name)!r}, "
                                 f"a run cannot have {getattr(human, name)!r}")
        context = self.diagram.CreateDefaultContext()
        if self.workers is not None:
            self.workers.set_seed(context, human, seed,
                                  duration=self.scenario.simulation.max_time)
        else:
            (script,) = worker_scripts(human, seed,
                                       duration=self.scenario.simulation.max_time)
            self.human_motion.set_script(self.human_motion.GetMyMutableContextFromRoot(context),
                                         script)
        for system in self.seeded:
            system.set_seed(system.GetMyMutableContextFromRoot(context), seed)
        plant = self.robot.plant
        plant_context = plant.GetMyMutableContextFromRoot(context)
        plant.SetPositions(plant_context, self.robot.model.robot, home)
        if self.physical is not None:
            plant.SetPositions(plant_context, self.physical.instance,
                               self.human_motion.positions(script, 0.0))
        return context


def _keep_human_out_of_contact(scene_graph: SceneGraph, human_plant: MultibodyPlant, instance, *,
                               proximity: bool) -> None:
    """The kinematic worker is seen by cameras and monitors but never touches the robot plant's
    contact solver: its geometry is filtered against everything where the truth blocks query it in
    this SceneGraph (`proximity`), else it has no proximity role here at all (the replay has its
    own SceneGraph; nothing in the loop asks this one for the worker's distances), which keeps
    it out of the contact engine's broad phase."""
    inspector = scene_graph.model_inspector()
    human_ids = instance_geometries(human_plant, inspector, instance, Role.kProximity)
    if not proximity:
        for geometry in human_ids:
            scene_graph.RemoveRole(human_plant.get_source_id(), geometry, Role.kProximity)
        return
    everything = GeometrySet(inspector.GetAllGeometryIds())
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(GeometrySet(human_ids), everything)
        .ExcludeWithin(GeometrySet(human_ids)))


def build_hrsf_screwing_diagram(setup: StudySetup, method: SafetyMethod, seed: int = 0, *,
                                bypass_limiter: bool = False,
                                monitored_area: MonitoredArea | None = None,
                                mutation: Mutation | None = None,
                                truth_in_loop: bool = False) -> HrsfScrewingDiagram:
    """The screwing Diagram for one safety approach; its default Context has the worker of `seed`
    (`HrsfScrewingDiagram.new_context` makes one for any seed).

    `bypass_limiter` feeds the robot its full speed whatever the safety logic says (the safety
    logic still runs and is logged): for showing that the SafetyMonitor catches what it must.
    `monitored_area` (for the perception approaches' PresenceTracker): by default the camera's
    presence zone in the cell (`cell_coverage.camera_presence_area`).
    `mutation` injects one defect (`hrsf_drake.mutations`) for the mutation tests of the judge.
    `truth_in_loop` keeps the SafetyMonitor and the judge's recorder in this Diagram with a
    kinematic worker too (by default they are replayed after the run from its log; with a physical
    worker they are always in the loop).
    """
    scenario = setup.scenario
    safety = scenario.safety
    mutation = mutation or NO_MUTATION
    approach = approach_of(method)
    builder = DiagramBuilder()
    robot = add_robot_plant(builder, scenario.robot, scenario.cell)
    scene_graph = robot.scene_graph
    physical = None
    if scenario.human.physical:
        # The compliant worker in the robot's own plant: contacts are simulated.
        physical = add_physical_mannequin(robot.plant, scene_graph,
                                          robot_instance=robot.model.robot,
                                          cell_instance=robot.model.cell,
                                          effort_scale=scenario.human.physical_effort_scale,
                                          hand_supports=scenario.human.physical_hand_supports,
                                          stature=scenario.human.stature)
        human_plant, human = robot.plant, physical.instance
        robot.plant.Finalize()
    else:
        # A kinematic worker in a plant of its own: seen by sensors and monitors, never touched.
        # Its geometry is in the loop's SceneGraph only where something there looks at it (a
        # camera, the truth blocks in the loop); else posing it would cost every robot step.
        posed = approach.renders_worker or truth_in_loop
        human_plant = MultibodyPlant(0.0)
        human_plant.set_name("human_plant")
        if posed:
            human_plant.RegisterAsSourceForSceneGraph(scene_graph)
        humans = [add_mannequin(human_plant, scene_graph if posed else None,
                                model_name=worker_model_name(i), stature=setup.mannequin.stature)
                  for i in range(len(setup.mannequin.instances))]
        human = humans[0]
        human_plant.Finalize()
        robot.plant.Finalize()
        for h in humans if posed else ():
            _keep_human_out_of_contact(scene_graph, human_plant, h, proximity=truth_in_loop)
    control = add_joint_controller(builder, robot, scenario.robot)

    # The worker(s).
    workers = None
    if physical is None:
        workers = add_kinematic_workers(
            builder, setup=setup, human_plant=human_plant, instances=humans,
            scene_graph=scene_graph if posed else None,
            robot_state=robot.plant.get_state_output_port(robot.model.robot), seed=seed)
        human_motion = workers.systems[0]
        human_position = workers.position
    else:
        worker = add_physical_worker(builder, scenario, seed, human_plant, physical)
        human_motion, human_position = worker.human_motion, worker.position

    # The robot's path.
    scaler = builder.AddNamedSystem("time_scaler", TrajectoryTimeScaler(
        setup.geometric_path, setup.speed_table, period=scenario.time_scaler.period,
        max_path_acceleration=scenario.time_scaler.max_path_acceleration))
    if physical is None:
        builder.Connect(scaler.GetOutputPort("desired_state"),
                        control.desired_state)
        builder.Connect(scaler.GetOutputPort("desired_acceleration"),
                        control.desired_acceleration)
    else:
        collision = add_collision_reaction(builder, scenario, robot, control, scaler)
        torque_stop = collision.stop

    # The robot's measured state (T_r) and its protective hull.
    period = safety.control_period
    n = robot.plant.num_positions(robot.model.robot)
    state_period = scenario.robot.time_step
    state_delay = builder.AddNamedSystem("robot_state_delay", DiscreteTimeDelay(
        state_period, max(1, int(round(safety.robot_state_latency / state_period))), 2 * n))
    builder.Connect(robot.plant.get_state_output_port(robot.model.robot),
                    state_delay.get_input_port())
    split = builder.AddNamedSystem("robot_state_split", Demultiplexer([n, n]))
    builder.Connect(state_delay.get_output_port(), split.get_input_port())
    hull = builder.AddNamedSystem("protective_hull", ProtectiveHull(
        setup.robot_model, setup.spheres, margin=safety.hull_margin))
    builder.Connect(split.get_output_port(0), hull.get_input_port())

    # The safety approach (diagrams/approaches.py): its blocks up to the speed cap.
    added = approach.add(ApproachInputs(
        builder=builder, setup=setup, method=method, seed=seed, robot=robot, hull=hull,
        human_position=human_position, mutation=mutation, monitored_area=monitored_area,
        path_state=scaler.GetOutputPort("path_state")))
    systems: dict[str, object] = {"hull": hull, **added.systems}
    logs: dict[str, VectorLogSink] = dict(added.logs)
    log_period = scenario.simulation.log_period
    stopping = setup.stopping_time
    cap_port, timing, ssm_parameters = added.speed_cap, added.timing, added.ssm_parameters

    plc_steps = max(0, int(round(safety.plc_delay / period)) - 1)
    # A mutation's hidden delay, unknown to S_p: a fraction of t_Lat-Max plus seconds.
    plc_steps += int(round(mutation.extra_latency(added.max_latency) / period))
    if bypass_limiter or mutation.bypass_limiter:
        full = builder.AddNamedSystem("bypass_full_speed",
                                      ConstantVectorSource([safety.full_speed]))
        builder.Connect(full.get_output_port(), scaler.GetInputPort("speed_cap"))
    elif plc_steps > 0:
        plc = builder.AddNamedSystem("plc_delay", DiscreteTimeDelay(period, plc_steps, 1))
        builder.Connect(cap_port, plc.get_input_port())
        builder.Connect(plc.get_output_port(), scaler.GetInputPort("speed_cap"))
    else:
        builder.Connect(cap_port, scaler.GetInputPort("speed_cap"))
    logs["speed_cap"] = LogVectorOutput(cap_port, builder, log_period)

    # The ground-truth monitor, with the danger model of this approach's own promise.
    danger_terms = SsmParameters(
        latency=timing.reaction_latency, stopping_time=stopping,
        robot_latency=safety.robot_state_latency, robot_speed=safety.full_speed, intrusion=0.0,
        human_uncertainty=(0.0, 0.0, 0.0), robot_uncertainty=tuple(safety.robot_uncertainty))
    danger = DangerModel(distance_near=danger_terms.terms(0.0).total,
                         distance_far=danger_terms.terms(math.inf).total,
                         reaction_time=timing.reaction_time)
    if workers is not None:
        # A closed-loop worker stands outside the approach's configured S_p (its own S_p where it
        # has none: the danger distance).
        workers.connect_protective_distance(builder, danger.distance_far if ssm_parameters is None
                                            else ssm_parameters.terms(math.inf).total)
    robot_state = robot.plant.get_state_output_port(robot.model.robot)
    truth_replay = safety_monitor = None
    if physical is None and not truth_in_loop:
        # The truth blocks replay the loop's log after the run (diagrams/truth_monitors.py).
        logs.update(add_truth_logs(builder, setup=setup, robot_state_port=robot_state,
                                   human_position_port=workers.plant_position))
        truth_replay = TruthReplay(setup, danger, len(humans))
    else:
        geometries = truth_geometries(scene_graph, robot.plant, robot.model.robot, human_plant,
                                      humans if physical is None else [human])
        safety_monitor, truth = add_truth_monitors(
            builder, setup=setup, danger=danger, geometries=geometries,
            query_port=scene_graph.get_query_output_port(), robot_state_port=robot_state)
        logs.update(truth)
    if physical is not None:
        contact_monitor = add_contact_monitor(builder, robot, physical,
                                              torque_stop.GetOutputPort("stop"), human_motion)
        systems.update(contact_monitor=contact_monitor, collision_stop=torque_stop,
                       collision_reaction=collision.reaction)
        logs["contact_force"] = LogVectorOutput(contact_monitor.GetOutputPort("contact_force"),
                                                builder, log_period)
        logs[WORKER_POSITION] = LogVectorOutput(human_position, builder, scenario.judge.period)

    for name, port in (
            ("iiwa_state", robot.plant.get_state_output_port(robot.model.robot)),
            ("path_state", scaler.GetOutputPort("path_state")),
            ("commanded_speed", scaler.GetOutputPort("commanded_speed")),
            ("phase", human_motion.GetOutputPort("phase"))):
        logs[name] = LogVectorOutput(port, builder, log_period)
    # What a run reads back, exported as <block>.<signal>.
    exported = [("time_scaler.finished", scaler.GetOutputPort("finished")),
                ("approach.speed_cap", cap_port)]
    if safety_monitor is not None:
        exported.append(("safety_monitor.report", safety_monitor.GetOutputPort("report")))
    if physical is not None:
        exported += [(f"collision_stop.{name}", torque_stop.GetOutputPort(name))
                     for name in ("stop", "stop_time")]
        exported += [(f"contact_monitor.{name}", contact_monitor.GetOutputPort(name))
                     for name in CONTACT_PEAKS + ("contact_events",)]
    for name, port in exported:
        builder.ExportOutput(port, name)
    diagram = builder.Build()
    diagram.set_name(f"hrsf_screwing_{method.name}")
    parts = HrsfScrewingDiagram(
        diagram=diagram, method=method, scenario=scenario, robot=robot, control=control,
        human_plant=human_plant, human_motion=human_motion, scaler=scaler,
        safety_monitor=safety_monitor, timing=timing, ssm_parameters=ssm_parameters, logs=logs,
        systems=systems, approach=approach, seeded=added.seeded, physical=physical,
        workers=workers, truth_replay=truth_replay)
    # Refuse an approach whose worker can reach its S_p envelope unseen (before any simulation).
    check_diagram_coverage(setup, parts)
    return parts
