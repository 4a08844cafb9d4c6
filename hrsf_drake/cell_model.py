"""The robot cell as a MultibodyPlant model: the iiwa with its screwdriver, welded into the cell.

One function adds the models to a plant, so that the simulation plant, the controller's plant and the
path planner all see the same cell. Drake model code only: no Diagram is built here.
"""

from __future__ import annotations

import dataclasses

from pydrake.geometry import SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from hrsf_drake import model_paths

IIWA_BASE_FRAME = "iiwa_link_0"
TCP_FRAME = "tcp"
FLANGE_FRAME = "iiwa_flange"


@dataclasses.dataclass(frozen=True)
class CellModel:
    iiwa: ModelInstanceIndex
    cell: ModelInstanceIndex


def add_robot_and_cell(plant: MultibodyPlant) -> CellModel:
    """Parses the cell and the iiwa into `plant` (not finalized) and welds them in place.

    The cell's root is welded to the world; the iiwa's link 0 to the cell's `robot_base` frame.
    """
    parser = Parser(plant)
    model_paths.configure_parser(parser)
    (cell,) = parser.AddModels(url=model_paths.CELL_URL)
    (iiwa,) = parser.AddModels(url=model_paths.IIWA_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("cell", cell))
    plant.WeldFrames(plant.GetFrameByName("robot_base", cell),
                     plant.GetFrameByName(IIWA_BASE_FRAME, iiwa))
    return CellModel(iiwa=iiwa, cell=cell)


def make_control_plant(time_step: float = 0.0) -> tuple[MultibodyPlant, CellModel]:
    """A finalized plant of the robot and the cell alone, for controllers and planners.

    The cell is welded, so the plant's state is the iiwa's 7 positions and 7 velocities.
    """
    plant = MultibodyPlant(time_step)
    model = add_robot_and_cell(plant)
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


def make_robot_model() -> RobotModel:
    plant, scene_graph = standalone_plant()
    model = add_robot_and_cell(plant)
    plant.Finalize()
    return RobotModel(plant, scene_graph, model)
