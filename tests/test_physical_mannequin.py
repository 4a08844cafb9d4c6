"""The compliant, PD-actuated mannequin in the robot's plant (hrsf_drake.physical_mannequin)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hrsf_drake import cell_model, contact_experiment, line_path, mannequin, physical_mannequin
from hrsf_drake.body_regions import BodyRegion as R
from hrsf_drake.diagrams.robot_station import add_joint_controller, add_robot_plant
from hrsf_drake.line_path import TrapezoidProfile
from hrsf_drake.scenario import RobotConfig
from hrsf_drake.systems.contact_monitor import REGIONS, ContactMonitor
from hrsf_drake.systems.stoppable_path_motion import StoppablePathMotion

# The TCP moves along +x at chest height into the chest of a mannequin facing the robot.
LINE_START = np.array([0.83, 0.0, 1.35])
LINE_LENGTH = 0.035  # 2 cm to the chest, then 1.5 cm into it
LINE_GUESS = [0.88, 1.24, 1.46, 1.66, -0.41, 0.82, 2.09]
# The chest box is the front half of the upper torso, from the base frame forward by its depth:
# facing the robot (-x), its front face is at x = 0.85.
MANNEQUIN_X = 0.85 + contact_experiment.part_shape("chest").width()


class Scene:
    """The robot plant with the physical mannequin; the robot's tool runs along the line, the
    mannequin's desired pose is the value of a source that each test sets in its own context."""

    def __init__(self):
        builder = DiagramBuilder()
        robot_config = RobotConfig(time_step=5e-4)
        robot = add_robot_plant(builder, robot_config)
        self.plant, self.robot = robot.plant, robot
        self.human = physical_mannequin.add_physical_mannequin(
            self.plant, robot.scene_graph, robot_instance=robot.model.robot,
            cell_instance=robot.model.cell, resolution_hint=0.01)
        self.plant.Finalize()
        self.pose_source = builder.AddSystem(ConstantVectorSource(
            np.zeros(2 * len(self.human.joint_names))))
        builder.Connect(self.pose_source.get_output_port(),
                        self.plant.get_desired_state_input_port(self.human.instance))
        control = add_joint_controller(builder, robot, robot_config)
        control_plant, _ = cell_model.make_control_plant()
        self.path = line_path.plan_line_path(control_plant, p_start=LINE_START,
                                             direction=[1, 0, 0], length=LINE_LENGTH,
                                             q_guess=LINE_GUESS)
        self.profile = TrapezoidProfile(0.0, LINE_LENGTH, 0.1, 1.0)
        motion = builder.AddSystem(StoppablePathMotion(self.path, self.profile, period=0.001))
        builder.Connect(motion.GetOutputPort("desired_state"),
                        control.desired_state)
        builder.Connect(motion.GetOutputPort("desired_acceleration"),
                        control.desired_acceleration)
        no_stop = builder.AddSystem(ConstantVectorSource(np.zeros(1)))
        builder.Connect(no_stop.get_output_port(), motion.GetInputPort("stop"))
        self.monitor = builder.AddSystem(ContactMonitor(
            self.human.geometry_regions, self.plant.time_step(),
            partners=self.human.robot_geometries))
        builder.Connect(self.plant.get_contact_results_output_port(),
                        self.monitor.get_input_port())
        self.diagram = builder.Build()

    def simulator(self, q_start, q_desired):
        """A simulator of a fresh context: the mannequin at `q_start` holding `q_desired`."""
        simulator = Simulator(self.diagram)
        context = simulator.get_mutable_context()
        self.pose_source.get_mutable_source_value(
            self.pose_source.GetMyMutableContextFromRoot(context)).SetFromVector(
            self.human.desired_state(self.plant, q_desired))
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        self.plant.SetPositions(plant_context, self.robot.model.robot, self.path.q(0.0))
        self.plant.SetPositions(plant_context, self.human.instance, q_start)
        return simulator, plant_context

    def pose(self, **joints):
        return mannequin.pose_vector(self.plant, self.human.instance, **joints)


@pytest.fixture(scope="module")
def scene():
    return Scene()


def test_mannequin_is_actuated_and_compliant(scene):
    plant, human = scene.plant, scene.human
    assert set(human.joint_names) == set(mannequin.joint_names())
    assert plant.get_desired_state_input_port(human.instance).size() == 2 * len(human.joint_names)
    assert len(human.geometry_regions) == 22 and len(human.compliance) == 22
    assert not plant.is_gravity_enabled(human.instance)
    for actuator_index in plant.GetJointActuatorIndices(human.instance):
        actuator = plant.get_joint_actuator(actuator_index)
        gains = actuator.get_controller_gains()
        assert gains.p == pytest.approx(actuator.effort_limit() / 0.1)
        assert gains.d == pytest.approx(gains.p * 0.05)


def test_mannequin_tracks_a_desired_pose(scene):
    # Away from the robot, so nothing touches it.
    q0 = scene.pose(base_x=1.6, base_y=0.3, base_yaw=np.pi)
    q_d = scene.pose(base_x=1.6, base_y=0.3, base_yaw=np.pi, lumbar_pitch=0.2,
                     shoulder_left_flexion=1.0, elbow_left=0.8, knee_right=0.3)
    simulator, plant_context = scene.simulator(q0, q_d)
    simulator.AdvanceTo(1.0)
    np.testing.assert_allclose(scene.plant.GetPositions(plant_context, scene.human.instance), q_d,
                               atol=5e-3)


def test_monitor_sees_the_tool_driven_into_the_chest(scene):
    q_d = scene.pose(base_x=MANNEQUIN_X, base_yaw=np.pi)
    simulator, plant_context = scene.simulator(q_d, q_d)
    simulator.AdvanceTo(scene.profile.duration + 0.05)
    monitor = scene.monitor
    context = monitor.GetMyContextFromRoot(simulator.get_context())
    peak_force = monitor.GetOutputPort("peak_force").Eval(context)
    peak_pressure = monitor.GetOutputPort("peak_pressure").Eval(context)
    peak_time = monitor.GetOutputPort("peak_force_time").Eval(context)
    chest = REGIONS.index(R.CHEST)
    assert peak_force[chest] > 20.0 and peak_pressure[chest] > 10.0
    # The contact began after the tool had covered the 2 cm to the chest.
    assert peak_time[chest] > scene.profile.time_at(0.02)
    others = [i for i in range(len(REGIONS)) if i != chest]
    assert np.all(peak_force[others] == 0.0)
    # The person yields a little but keeps the pose.
    np.testing.assert_allclose(scene.plant.GetPositions(plant_context, scene.human.instance), q_d,
                               atol=0.05)


def test_needs_a_discrete_plant():
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    plant.RegisterAsSourceForSceneGraph(SceneGraph())
    with pytest.raises(ValueError, match="discrete"):
        physical_mannequin.add_physical_mannequin(plant, None)
