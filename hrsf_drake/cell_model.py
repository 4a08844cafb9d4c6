"""The robot cell as a MultibodyPlant model: a robot of the registry (`robots.py`, the iiwa by
default) with its screwdriver, welded into the cell.

One function adds the models to a plant, so that the simulation plant, the controller's plant and the
path planner all see the same cell. Drake model code only: no Diagram is built here.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import (
    Box, Cylinder, GeometryInstance, MakePhongIllustrationProperties, SceneGraph)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from hrsf_drake import model_paths
from hrsf_drake.cell_config import CellConfig, GuardConfig
from hrsf_drake.robots import IIWA7, RobotSpec

TCP_FRAME = "tcp"  # every robot's tool-centre point (robots.py)


@dataclasses.dataclass(frozen=True)
class CellModel:
    robot: ModelInstanceIndex  # the controlled robot
    cell: ModelInstanceIndex
    spec: RobotSpec  # the registry's entry of the robot


# Guard colours (RGBA) by kind.
GUARD_COLOURS = {"fence": (0.95, 0.75, 0.10, 1.0), "wall": (0.75, 0.75, 0.72, 1.0),
                 "light_curtain": (0.20, 0.20, 0.22, 1.0)}


def guard_shapes(guard: GuardConfig) -> list[tuple[str, object, RigidTransform]]:
    """The guard's shapes in the world frame: (name suffix, shape, X_WG). A fence or a wall is one
    panel along its segment; a light curtain its two posts (the beams are not geometry)."""
    a, b = np.asarray(guard.start, dtype=float), np.asarray(guard.end, dtype=float)
    if guard.kind == "light_curtain":
        post = Cylinder(guard.thickness / 2, guard.height)
        return [(f"post_{k}", post, RigidTransform([p[0], p[1], guard.height / 2]))
                for k, p in enumerate((a, b))]
    middle = 0.5 * (a + b)
    return [("panel", Box(guard.length, guard.thickness, guard.height),
             RigidTransform(RollPitchYaw(0, 0, guard.yaw),
                            [middle[0], middle[1], guard.height / 2]))]


def add_guards(plant: MultibodyPlant, cell: ModelInstanceIndex, guards) -> None:
    """Registers each guard's shapes as visual and proximity geometry of the cell's body, so that
    the scanner takes them as background, contacts and monitors see them, and cameras render walls
    and light-curtain posts (labelled as the cell: the known-scene filter removes them).

    A fence is a wire mesh (machine guards: wires of a few mm, meshes of 20-50 mm): sub-pixel for
    the RGB-D camera at its working distance (about 13 mm per pixel at 4 m, 424 x 240), so it is
    illustration geometry only (drawn in a visualizer, not rendered by cameras)."""
    body = plant.GetBodyByName("cell", cell)
    friction = CoulombFriction(0.6, 0.5)
    for k, guard in enumerate(guards):
        rgba = np.array(GUARD_COLOURS[guard.kind])
        for suffix, shape, X_WG in guard_shapes(guard):
            name = f"guard_{k}_{guard.kind}_{suffix}"
            if guard.kind == "fence":
                instance = GeometryInstance(X_WG, shape, name)
                instance.set_illustration_properties(MakePhongIllustrationProperties(rgba))
                plant.RegisterVisualGeometry(body, instance)
            else:
                plant.RegisterVisualGeometry(body, X_WG, shape, name, rgba)
            plant.RegisterCollisionGeometry(body, X_WG, shape, name, friction)


def add_robot_and_cell(plant: MultibodyPlant, cell_config: CellConfig | None = None,
                       robot: RobotSpec = IIWA7) -> CellModel:
    """Parses the cell and `robot` into `plant` (not finalized) and welds them in place.

    The cell's root is welded to the world; the robot's base frame to the cell's `robot_base`.
    The cell's guards (`cell_config.guards`; None: the default cell's) become geometry of the cell
    where the plant has a SceneGraph.
    """
    parser = Parser(plant)
    model_paths.configure_parser(parser)
    (cell,) = parser.AddModels(url=model_paths.CELL_URL)
    (instance,) = parser.AddModels(url=robot.url)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("cell", cell))
    plant.WeldFrames(plant.GetFrameByName("robot_base", cell),
                     plant.GetFrameByName(robot.base_frame, instance))
    if plant.geometry_source_is_registered():
        add_guards(plant, cell, (cell_config or CellConfig()).guards)
    return CellModel(robot=instance, cell=cell, spec=robot)


def make_control_plant(time_step: float = 0.0,
                       robot: RobotSpec = IIWA7) -> tuple[MultibodyPlant, CellModel]:
    """A finalized plant of `robot` and the cell alone, for controllers and planners.

    The cell is welded, so the plant's state is the robot's joint positions and velocities.
    """
    plant = MultibodyPlant(time_step)
    model = add_robot_and_cell(plant, robot=robot)
    plant.Finalize()
    return plant, model


@dataclasses.dataclass
class RobotModel:
    """A finalized robot-and-cell plant with its own SceneGraph, for kinematics and geometry.

    Not part of any Diagram: blocks use it for forward kinematics (with their own contexts) and
    for the shapes of the robot's geometry.
    """

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model: CellModel


def standalone_plant() -> tuple[MultibodyPlant, SceneGraph]:
    """A continuous MultibodyPlant registered with its own SceneGraph, outside any Diagram."""
    scene_graph = SceneGraph()
    plant = MultibodyPlant(0.0)
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    return plant, scene_graph


def make_robot_model(cell_config: CellConfig | None = None,
                     robot: RobotSpec = IIWA7) -> RobotModel:
    plant, scene_graph = standalone_plant()
    model = add_robot_and_cell(plant, cell_config, robot)
    plant.Finalize()
    return RobotModel(plant, scene_graph, model)


def robot_base_position(plant) -> np.ndarray:
    """p_W (3,) of the robot's base frame in a cell model's plant: a point of its base axis."""
    return plant.GetFrameByName("robot_base").CalcPoseInWorld(
        plant.CreateDefaultContext()).translation()
