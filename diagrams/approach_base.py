"""The interface between the screwing Diagram and a safety approach (the registry: `approaches.py`).

The builder (`hrsf_screwing.py`) makes the robot, the worker, the time scaler and the robot's measured
state and hull, then hands an `ApproachInputs` to the approach's `add`, which adds its blocks and
returns an `ApproachParts`: the speed-cap port that feeds the safety PLC, its latency chain
(`hrsf_drake.timing.Timing`), its S_p parameters (where it has an SSM), its systems and its logs. The
builder then adds the PLC, the monitors and the judge's recorder, the same for every approach.
"""

from __future__ import annotations

import dataclasses
import typing

from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import VectorLogSink

from hrsf_drake.mutations import Mutation
from hrsf_drake.presence import MonitoredArea
from hrsf_drake.safety_methods import SafetyKind, SafetyMethod
from hrsf_drake.scenario import Scenario
from hrsf_drake.systems.separation_monitor import SsmParameters
from hrsf_drake.timing import Timing

if typing.TYPE_CHECKING:
    from hrsf_drake.diagrams.robot_station import RobotPlant
    from hrsf_drake.diagrams.study_setup import StudySetup
    from hrsf_drake.systems.protective_hull import ProtectiveHull


@dataclasses.dataclass
class ApproachInputs:
    """What the builder gives a safety approach."""

    builder: DiagramBuilder
    setup: StudySetup
    method: SafetyMethod
    seed: int
    robot: RobotPlant
    hull: ProtectiveHull  # the robot's protective hull from its measured (delayed) state
    human_position: OutputPort  # the worker's true joint positions (what sensors look at)
    mutation: Mutation
    monitored_area: MonitoredArea | None  # the presence tracker's zone (None: the default)
    # The time scaler's [s, s_dot, waypoint, dwelling]: where the robot is on its path.
    path_state: OutputPort | None = None

    @property
    def scenario(self) -> Scenario:
        return self.setup.scenario


@dataclasses.dataclass
class ApproachParts:
    """What a safety approach gives the builder."""

    speed_cap: OutputPort  # the cap z_dot_max (m/s) before the safety PLC
    timing: Timing
    # The latency a mutation's hidden delay is a fraction of (t_Lat-Max for a perception method).
    max_latency: float
    ssm_parameters: SsmParameters | None = None
    systems: dict[str, object] = dataclasses.field(default_factory=dict)
    logs: dict[str, VectorLogSink] = dataclasses.field(default_factory=dict)
    # Systems with a per-run seed (`set_seed(context, seed)`), drawn again in every new Context.
    seeded: list = dataclasses.field(default_factory=list)


class Approach:
    """A kind of safety approach: the names it answers to, how it is built, and what the coverage
    check and the judge read from its data sheets. Subclasses override `kind`, `methods`, `add`,
    and where they have a sensor, `monitored_area` and `declared_sensing`."""

    kind: SafetyKind | str
    # Whether its methods are in the study's default list (`approaches.DEFAULT_METHODS`).
    in_default_study: bool = False
    # Whether a sensor of its renders the worker (a camera on the loop's SceneGraph): only then
    # is the kinematic worker's geometry posed in that SceneGraph at every step.
    renders_worker: bool = False

    def methods(self) -> tuple[SafetyMethod, ...]:
        """Every method (name, title) of this kind."""
        raise NotImplementedError

    def add(self, inputs: ApproachInputs) -> ApproachParts:
        """Adds the approach's blocks to `inputs.builder`."""
        raise NotImplementedError

    def run_human(self, human):
        """The worker (a HumanConfig) of this approach's runs, given the scenario's: the same one
        for every approach but `human_absent`, whose runs have none (`enabled` false)."""
        return human

    def monitored_area(self, setup: StudySetup, parts) -> object | None:
        """The floor cells its sensor monitors (`coverage.MonitoredArea`-like boolean grid of
        `cell_coverage`), or None for an approach without a sensor, which needs no coverage."""
        return None

    def declared_sensing(self, method: SafetyMethod, scenario: Scenario) -> float:
        """The sensor's worst case plus t_Adj (s) as the cell's data sheets declare it, for the
        judge's Rule C (never from the approach's Diagram). Without a sensor: t_Adj alone."""
        return scenario.safety.plc_delay
