"""What every run of one scenario shares (the path, its speed table, the models, the speed preset),
computed once, and each perception method's preset as the scenario scales it."""

from __future__ import annotations

import dataclasses
import math

from pydrake.math import RigidTransform

from hrsf_drake.adversary import worker_count
from hrsf_drake.cell_model import RobotModel, make_robot_model, robot_base_position
from hrsf_drake.mannequin import MannequinModel, make_mannequin_model
from hrsf_drake.path_speed import PathSpeedTable, RobotKinematics, path_speed_table
from hrsf_drake.restricted_space import RestrictedSpace, task_restricted_space
from hrsf_drake.perception.methods import PAPER_PRESETS, MethodPreset, load_measured_presets
from hrsf_drake.robot_geometry import RobotSpheres, robot_bounding_spheres
from hrsf_drake.safety_methods import SafetyKind, SafetyMethod
from hrsf_drake.scenario import Scenario
from hrsf_drake.screwing_path import GeometricPath, ScrewingPath, plan_screwing_path
from hrsf_drake.speed_presets import SpeedPreset, preset_by_name
from hrsf_drake.ssm_bounds import braking_bound


def uses_measured_presets(method: SafetyMethod, scenario) -> bool:
    """The measured presets for a network in the loop and for the oracles with
    `perception.presets: measured`; else the paper's."""
    return method.kind is SafetyKind.MODEL or scenario.perception.presets == "measured"


@dataclasses.dataclass
class StudySetup:
    """Everything the runs of one scenario share, computed once."""

    scenario: Scenario
    path: ScrewingPath
    geometric_path: GeometricPath
    speed_table: PathSpeedTable
    robot_model: RobotModel
    spheres: RobotSpheres
    mannequin: MannequinModel
    preset: SpeedPreset
    X_WC: RigidTransform
    braking_time: float  # s, the time scaler's longest braking to the most restrictive speed

    @property
    def stopping_time(self) -> float:
        """T_s of the whole body: configured, or the braking time when it is null (derived)."""
        configured = self.scenario.safety.stopping_time
        return self.braking_time if configured is None else configured


def prepare_study(scenario: Scenario) -> StudySetup:
    path = plan_screwing_path(scenario.path, scenario.robot)
    geometric = path.geometric_path()
    robot_model = make_robot_model(scenario.cell, scenario.robot.spec)
    spheres = robot_bounding_spheres(robot_model.plant, robot_model.scene_graph.model_inspector(),
                                     robot_model.model.robot)
    table = path_speed_table(robot_model.plant, RobotKinematics(robot_model.plant, spheres),
                             geometric, step=scenario.time_scaler.speed_table_step)
    context = robot_model.plant.CreateDefaultContext()
    X_WC = robot_model.plant.GetFrameByName("camera_mount").CalcPoseInWorld(context)
    preset = preset_by_name(scenario.safety.speed_preset, scenario.robot.spec)
    return StudySetup(
        scenario=scenario, path=path, geometric_path=geometric, speed_table=table,
        robot_model=robot_model, spheres=spheres,
        mannequin=make_mannequin_model(worker_count(scenario.human), scenario.human.stature),
        preset=preset, X_WC=X_WC,
        braking_time=braking_bound(
            table.s, table.g, max_path_acceleration=scenario.time_scaler.max_path_acceleration,
            period=scenario.time_scaler.period, z=preset.most_restrictive,
            full_speed=scenario.safety.full_speed).stopping_time)


def method_preset(method: SafetyMethod, scenario: Scenario) -> MethodPreset:
    """The method's preset, scaled by the scenario's latency and error factors: the measured one
    (`models/perception/measured_presets.json`) for a network in the loop and for the oracles when
    `perception.presets` is "measured", else the paper's."""
    perception = scenario.perception
    if uses_measured_presets(method, scenario):
        preset = load_measured_presets()[method.perception]
    else:
        preset = PAPER_PRESETS[method.perception]
    if perception.latency_scale == 1.0 and perception.error_scale == 1.0:
        return preset
    return dataclasses.replace(
        preset, max_latency=preset.max_latency * perception.latency_scale,
        error_bound=tuple(b * perception.error_scale for b in preset.error_bound),
        source=f"{preset.source}, latency x{perception.latency_scale:g}, "
               f"error x{perception.error_scale:g}")


def task_space(setup: StudySetup) -> RestrictedSpace:
    """The task's restricted space (`hrsf_drake.restricted_space`) of the setup's robot and path
    (computed once per setup: every laser-scanner Diagram built from it asks for it)."""
    cached = getattr(setup, "_task_space", None)
    if cached is None:
        plant = setup.robot_model.plant
        cached = setup._task_space = task_restricted_space(
            plant, RobotKinematics(plant, setup.spheres), setup.spheres, setup.geometric_path,
            setup.speed_table, robot_base_position(plant))
    return cached


def restricted_space_radius(setup: StudySetup) -> float:
    """The cell's restricted space about the base axis (m): declared (`cell.restricted_space_radius`),
    else the task's own (`task_space`)."""
    declared = setup.scenario.cell.restricted_space_radius
    return declared if declared is not None else task_space(setup).radius


def field_contour_margin(setup: StudySetup) -> float:
    """How far (m) a protective field drawn on the cell's floor grid reaches beyond the disc it is
    drawn from: half a grid cell's diagonal, so that every cell whose centre is in the disc lies in
    the field whole (what the coverage check asks of a cell a worker can stand in)."""
    return setup.scenario.cell.grid_resolution / math.sqrt(2)


def scanner_hazard_radius(setup: StudySetup) -> float:
    """The radius (m) about the base axis that the laser scanner's field grows by S: the configured
    `scanner.hazard_radius`, else the cell's restricted space with the field's contour margin."""
    scenario = setup.scenario
    if scenario.scanner.hazard_radius is not None:
        return scenario.scanner.hazard_radius
    return restricted_space_radius(setup) + field_contour_margin(setup)
