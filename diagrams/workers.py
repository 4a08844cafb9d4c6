"""The kinematic workers of the screwing Diagram: one or two mannequins in the human plant, each
driven by a script (`HumanMotion`) or closed-loop (`ClosedLoopWorker`).

    HumanMotion / ClosedLoopWorker (per worker) ──▶ Multiplexer ──▶ position (sensors' input)
                                                           └──▶ MatrixGain (plant order)
                                                                 ──▶ MultibodyPositionToGeometryPose
                                                                     (where a SceneGraph is given)

With one worker the worker's `human_position` is the sensors' input and drives the geometry as
before. The closed-loop worker reads the robot's true state; its `protective_distance` input (the
approach's far S_p) is connected by the builder once the approach's S_p is known
(`connect_protective_distance`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain, Multiplexer
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from hrsf_drake.adversary_scripts import worker_scripts
from hrsf_drake.systems.closed_loop_worker import ClosedLoopWorker
from hrsf_drake.systems.human_motion import HumanMotion, mannequin_position_order


@dataclasses.dataclass
class Workers:
    systems: list  # per worker: HumanMotion or ClosedLoopWorker
    position: OutputPort  # every worker's joint positions, one instance after the other
    phase: OutputPort  # the first worker's phase
    protective_distance: InputPort | None  # the closed-loop worker's S_p input, if any
    plant_position: OutputPort  # the human plant's q (every worker, in the plant's order)

    def set_seed(self, root_context, human, seed: int, *, duration: float) -> None:
        """Draws every worker of this Context from `seed`."""
        for system, script in zip(self.systems, worker_scripts(human, seed, duration=duration)):
            context = system.GetMyMutableContextFromRoot(root_context)
            if script is None:
                system.set_seed(context, seed)
            else:
                system.set_script(context, script)

    def connect_protective_distance(self, builder: DiagramBuilder, distance: float) -> None:
        """Gives the closed-loop worker the approach's far S_p (m); nothing without one."""
        if self.protective_distance is None:
            return
        source = builder.AddNamedSystem("worker_protective_distance",
                                        ConstantVectorSource([distance]))
        builder.Connect(source.get_output_port(), self.protective_distance)


def _plant_order(plant, instances) -> np.ndarray:
    """The matrix mapping the instances' positions, one after the other, onto the plant's q."""
    P = np.zeros((plant.num_positions(), plant.num_positions()))
    offset = 0
    for instance in instances:
        columns = plant.GetPositionsFromArray(
            instance, np.arange(plant.num_positions(), dtype=float)).astype(int)
        for j, g in enumerate(columns):
            P[g, offset + j] = 1.0
        offset += len(columns)
    return P


def add_kinematic_workers(builder: DiagramBuilder, *, setup, human_plant, instances,
                          scene_graph, robot_state: OutputPort, seed: int) -> Workers:
    """The workers of `setup.scenario.human` on the human plant's mannequin `instances` (one per
    worker), posing their geometry in `scene_graph` (None: the human plant has no SceneGraph)."""
    scenario = setup.scenario
    human = scenario.human
    scripts = worker_scripts(human, seed, duration=scenario.simulation.max_time)
    if len(scripts) != len(instances):
        raise ValueError(f"{len(scripts)} workers but {len(instances)} mannequin instances")
    systems, sp_port = [], None
    for i, (script, instance) in enumerate(zip(scripts, instances)):
        order = mannequin_position_order(human_plant, instance)
        name = "human_motion" if i == 0 else f"human_motion_{i + 1}"
        if script is None:
            system = builder.AddNamedSystem(name, ClosedLoopWorker(
                human.adversary, robot=setup.robot_model, spheres=setup.spheres,
                mannequin=setup.mannequin, position_order=order, period=human.sample_period,
                seed=seed))
            builder.Connect(robot_state, system.GetInputPort("robot_state"))
            sp_port = system.GetInputPort("protective_distance")
        else:
            system = builder.AddNamedSystem(name, HumanMotion(script, order,
                                                              period=human.sample_period))
        systems.append(system)
    if len(systems) == 1:
        position = plant_position = systems[0].GetOutputPort("human_position")
    else:
        sizes = [human_plant.num_positions(i) for i in instances]
        mux = builder.AddNamedSystem("human_positions", Multiplexer(sizes))
        for k, system in enumerate(systems):
            builder.Connect(system.GetOutputPort("human_position"), mux.get_input_port(k))
        position = mux.get_output_port()
        to_plant = builder.AddNamedSystem("human_plant_order",
                                          MatrixGain(_plant_order(human_plant, instances)))
        builder.Connect(position, to_plant.get_input_port())
        plant_position = to_plant.get_output_port()
    if scene_graph is not None:
        to_pose = builder.AddNamedSystem("human_geometry_pose",
                                         MultibodyPositionToGeometryPose(human_plant))
        builder.Connect(plant_position, to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(),
                        scene_graph.get_source_pose_port(human_plant.get_source_id()))
    return Workers(systems, position, systems[0].GetOutputPort("phase"), sp_port, plant_position)
