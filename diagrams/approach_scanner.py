"""The laser-scanner baseline: a 2D safety laser scanner with an ISO 13855 protective field, not
body-part aware (full speed while its field is clear, the most restrictive speed while intruded)."""

from __future__ import annotations

import math

from pydrake.systems.primitives import LogVectorOutput

from hrsf_drake.laser_scanner import (
    ScannerGeometry, cell_scanner_geometry, protective_field_distance, scanner_exit_margin)
from hrsf_drake.safety_methods import SafetyKind, SafetyMethod
from hrsf_drake.scenario import Scenario
from hrsf_drake.diagrams.approach_base import Approach, ApproachInputs, ApproachParts
from hrsf_drake.diagrams.cell_coverage import scanner_area
from hrsf_drake.diagrams.study_setup import scanner_hazard_radius
from hrsf_drake.systems.laser_scanner import LaserScanner
from hrsf_drake.timing import machine_stopping_time, sensor_timing


class LaserScannerApproach(Approach):
    kind = SafetyKind.SCANNER
    in_default_study = True

    def methods(self):
        return (SafetyMethod(self.kind.value, self.kind, title="Laser Scanner"),)

    def add(self, inputs: ApproachInputs) -> ApproachParts:
        builder, setup, scenario = inputs.builder, inputs.setup, inputs.scenario
        config, safety = scenario.scanner, scenario.safety
        period, stopping = safety.control_period, setup.stopping_time
        geometry = scanner_geometry(setup, scenario)
        scanner = builder.AddNamedSystem("laser_scanner", LaserScanner(
            geometry, setup.mannequin, scan_period=config.scan_period,
            response_time=config.response_time, full_speed=safety.full_speed,
            restrictive_speed=setup.preset.most_restrictive,
            exit_margin=scanner_exit_margin(config)))
        builder.Connect(inputs.human_position, scanner.get_input_port())
        timing = sensor_timing(config.response_time, plc_delay=safety.plc_delay,
                               control_period=period, stopping_time=stopping)
        logs = {"intrusion": LogVectorOutput(scanner.GetOutputPort("intrusion"), builder,
                                             scenario.simulation.log_period)}
        return ApproachParts(speed_cap=scanner.GetOutputPort("speed_cap"), timing=timing,
                             max_latency=timing.reaction_latency,
                             systems={"scanner": scanner, "scanner_geometry": geometry},
                             logs=logs)

    def monitored_area(self, setup, parts):
        return scanner_area(setup, parts.systems["scanner_geometry"])

    def declared_sensing(self, method: SafetyMethod, scenario: Scenario) -> float:
        """The scanner's response time from its data sheet, plus t_Adj."""
        return scenario.scanner.response_time + scenario.safety.plc_delay


def scanner_geometry(setup, scenario: Scenario) -> ScannerGeometry:
    """The scanner's beams and its ISO 13855 protective field in the study's cell (the field
    distance from the robot's reaction time, the scanner's response time and its scan height)."""
    config, safety = scenario.scanner, scenario.safety
    robot_reaction = machine_stopping_time(plc_delay=safety.plc_delay,
                                           control_period=safety.control_period,
                                           stopping_time=setup.stopping_time)
    plant = setup.robot_model.plant
    field_distance = protective_field_distance(
        robot_reaction_time=robot_reaction, response_time=config.response_time,
        height=plant.GetFrameByName("laser_scanner").CalcPoseInWorld(
            plant.CreateDefaultContext()).translation()[2])
    return cell_scanner_geometry(
        setup.robot_model, scan_angle=math.radians(config.scan_angle_deg),
        angular_resolution=math.radians(config.angular_resolution_deg),
        max_range=config.max_range, hazard_radius=scanner_hazard_radius(setup),
        field_distance=field_distance)
