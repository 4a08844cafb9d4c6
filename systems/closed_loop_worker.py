"""ClosedLoopWorker: an adversarial worker who reads the robot's true state and the approach's S_p."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hrsf_drake import hull as hull_math
from hrsf_drake import iso13855
from hrsf_drake.adversary import AdversaryConfig
from hrsf_drake.adversary_scripts import arm_length
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.cell_model import TCP_FRAME, RobotModel
from hrsf_drake.human_motion import (
    JOINTS, TURN_RATE, gait_offsets, jittered, stride, uniform_in, wrap_angle)
from hrsf_drake.mannequin import MannequinModel, body_surface_points
from hrsf_drake.mannequin_scaling import stature_scale
from hrsf_drake.path_speed import RobotKinematics
from hrsf_drake.robot_geometry import RobotSpheres
from hrsf_drake.systems.human_motion import mannequin_position_order
from hrsf_drake.systems.plant_context_cache import PlantContextValue, declare_positions_cache

_INDEX = {name: i for i, name in enumerate(JOINTS)}
# The worker's base stays outside the robot's table (models/cell/cell.urdf: 1.3 x 1.0 m top at
# x = 0.35) grown by 0.2 m: it walks around the table, not through it; its arms reach over it.
KEEP_OUT = (-0.5, 1.2, -0.7, 0.7)
# Going for the tool: the torso leans in by up to this (rad), and the worker walks in until the
# right fingertip's reach passes this far (m) beyond the tool point (into the tool and flange).
ATTACK_LEAN = 0.35
OVERREACH = 0.10
# The worker's largest acceleration (m/s^2) and the gain (1/s) with which it keeps its distance.
ACCELERATION = 3.0
GAIN = 4.0
# It counts as standing at its set distance within this (m).
SETTLED = 0.03
# Gait amplitude 1 from this walking speed (m/s) on.
FULL_GAIT_SPEED = 1.0
WAIT, APPROACH, ATTACK, LUNGE = 0.0, 1.0, 2.0, 3.0
# State: x, y, yaw, walking speed, distance walked, arm flexion, mode, time settled (NaN: not yet),
# start delay, hold time, the side of the hand that goes for the tool (1 right, -1 left), the tool's
# still time before a lunge (0: it lunges while the tool moves), the time the tool stopped (NaN:
# moving).
(_X, _Y, _YAW, _V, _WALKED, _ARM, _MODE, _SETTLED, _DELAY, _HOLD, _SIDE, _STILL,
 _STILL_SINCE) = range(13)


class ClosedLoopWorker(LeafSystem):
    """A worker who walks at the robot's tool: straight at it (`follow_tool`), or first to just
    outside the approach's S_p, stays there, then steps in (`stand_outside`), or lunges from there
    while the tool moves (`lunge`).

    .. pydrake_system::

        name: ClosedLoopWorker
        input_ports:
        - robot_state
        - protective_distance
        output_ports:
        - human_state
        - human_position
        - phase

    - ``robot_state`` (14): the robot's TRUE [q; v] (the worker sees the robot, not its sensors).
    - ``protective_distance`` (1): the approach's configured S_p far from the robot (m), from the
      builder (a constant source).
    - ``human_state`` (2n): [q; 0] of the mannequin instance, in the plant's order (velocities 0:
      this worker is kinematic only).
    - ``human_position`` (n): q alone, as `HumanMotion`'s.
    - ``phase`` (1): 0 while walking in or standing outside S_p, 1 once it goes for the tool.

    Every `period` (a periodic discrete update; state in the Context): the robot's tool point and
    its protective cuboid (the bounding spheres' box, as `ProtectiveHull` makes it) from the true
    state, and the worker's distance d = the smallest distance of its body's surface points to that
    cuboid (what the oracles measure). The base walks along the horizontal line to the tool at the
    speed that drives its error to zero: d - (S_p + `margin`) while standing outside; going for the
    tool, the right shoulder's distance to the tool minus the arm's length less 10 cm (it turns its
    right shoulder to face the tool, leans in, and both straight arms swing up to point at the
    tool, so that the right hand goes 10 cm into the tool). At most `speed` (<= 1.6 m/s),
    accelerating at most 3 m/s^2, slowing in time to stop, stepping back if the robot comes closer;
    its base never enters the table's footprint (`KEEP_OUT`). The arms swing no faster than
    `hand_speed` (<= 2.0 m/s) minus the walking speed at the fingertips, and every step is shortened
    where needed so that no point of the hands within 0.5 m of the cuboid moves faster than
    `hand_speed` (the gait's arm swing and turning included: ISO 13855). The gait is
    `human_motion.gait_offsets`, its phase the distance walked. The start point and delay and the
    time outside S_p are drawn from the seed (a parameter, `set_seed`) at initialization.

    `lunge`: it stands as `stand_outside` (with `lead_hand`, turned and with both arms already
    pointing at the tool, so that the hand is what stands at S_p + `margin`); after its hold time,
    at the first update at which the tool point moves faster than `tool_speed` (J(q) v of the true
    state), or, where its still time (drawn from `still_time`) is > 0, once the tool has been
    slower than that for the still time (timed to the robot's dwell), it goes for the tool with the hand whose shoulder is nearer to it, at full `speed`
    until the shoulder is within the arm's reach (it does not slow down to stop there: it brakes at
    3 m/s^2 only once past it, or where the table stops it), its arms swinging at the tool as
    above: the attacker of the margins, who keeps closing at v_h until the robot is slow.
    """

    def __init__(self, config: AdversaryConfig, *, robot: RobotModel, spheres: RobotSpheres,
                 mannequin: MannequinModel, position_order: np.ndarray, period: float,
                 seed: int = 0, surface_spacing: float = 0.06):
        super().__init__()
        if not config.closed_loop:
            raise ValueError(f"adversary kind {config.kind!r} is not closed-loop")
        if not period > 0:
            raise ValueError(f"period must be > 0 s, got {period}")
        self._config = config
        self._period = period
        self._order = np.asarray(position_order, dtype=int)
        self._n = len(self._order)
        # The worker's own body, posed from its state, for its distance to the robot.
        self._body_plant = mannequin.plant
        self._scratch = None
        self._body_instance = mannequin.instance
        self._body_order = mannequin_position_order(mannequin.plant, mannequin.instance)
        self._parts = body_surface_points(mannequin.plant, mannequin.scene_graph.model_inspector(),
                                          mannequin.instance, surface_spacing)
        # The lumbar joint and the right shoulder standing at the origin (the arms pivot there).
        standing = mannequin.plant.CreateDefaultContext()
        self._p_lumbar = mannequin.plant.GetJointByName(
            "lumbar_pitch", mannequin.instance).frame_on_child().CalcPoseInWorld(
            standing).translation()
        self._p_shoulder = mannequin.plant.GetJointByName(
            "shoulder_right_flexion", mannequin.instance).frame_on_child().CalcPoseInWorld(
            standing).translation()
        # The body's lengths of the mannequin's stature (the model is scaled; so are these).
        self._arm_length = arm_length(mannequin.stature)
        self._stride = stride(mannequin.stature)
        # A lunge also limits its fingertips (make_mannequin.py: 0.19 m below the wrist at 1.75 m),
        # which the surface points miss, swinging past them (the other kinds as they always were).
        self._tips = [] if config.kind != "lunge" else [
            (mannequin.plant.GetBodyByName(f"hand_{side}", mannequin.instance).index(),
             np.array([[0.0, 0.0, -0.19 * stature_scale(mannequin.stature)]]))
            for side in ("left", "right")]
        self._robot_plant = robot.plant
        self._kinematics = RobotKinematics(robot.plant, spheres)
        self._spheres = spheres
        self._tcp = robot.plant.GetFrameByName(TCP_FRAME)
        self._robot_instance = robot.model.robot
        self._seed_index = self.DeclareAbstractParameter(AbstractValue.Make(int(seed)))
        n_robot = robot.plant.num_positions(robot.model.robot)
        self._robot_port = self.DeclareVectorInputPort("robot_state", 2 * n_robot)
        self._sp_port = self.DeclareVectorInputPort("protective_distance", 1)
        self._robot_context = declare_positions_cache(self, robot.plant, robot.model.robot,
                                                      self._robot_port, state_port=True)
        self._state = self.DeclareDiscreteState(self._initial(seed))
        self._body_context = self.DeclareCacheEntry(
            "body_context", ValueProducer(allocate=lambda: AbstractValue.Make(
                PlantContextValue(mannequin.plant.CreateDefaultContext())),
                calc=self._calc_body_context), {self.xd_ticket()})
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort("human_state", 2 * self._n, self._calc_state,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("human_position", self._n, self._calc_position,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("phase", 1, self._calc_phase, prerequisites_of_calc=ticket)

    def set_seed(self, context, seed: int) -> None:
        """Draws this Context's worker from another seed (at the simulator's initialization)."""
        context.get_mutable_abstract_parameter(self._seed_index).set_value(int(seed))

    def _initial(self, seed: int) -> np.ndarray:
        rng = np.random.default_rng(seed)
        x, y = jittered(rng, self._config.start, self._config.start_jitter)
        delay = uniform_in(rng, self._config.start_delay)
        hold = uniform_in(rng, self._config.hold_time)
        x_state = np.zeros(13)
        x_state[[_X, _Y, _DELAY, _HOLD, _SIDE]] = x, y, delay, hold, 1.0
        x_state[_YAW] = math.atan2(-y, 0.35 - x)  # towards the table
        x_state[_SETTLED] = x_state[_STILL_SINCE] = math.nan
        if self._config.kind == "lunge":  # (drawn last: the other kinds' draws stay as they were)
            x_state[_STILL] = uniform_in(rng, self._config.still_time)
        return x_state

    def joint_positions(self, x_state: np.ndarray) -> np.ndarray:
        """The worker's joint positions in `human_motion.JOINTS` order for a state vector."""
        q = np.zeros(len(JOINTS))
        q[_INDEX["base_x"]], q[_INDEX["base_y"]], q[_INDEX["base_yaw"]] = x_state[:3]
        fade = min(1.0, abs(x_state[_V]) / FULL_GAIT_SPEED)
        phi = 2.0 * math.pi * x_state[_WALKED] / self._stride
        for name, offset in gait_offsets(phi, fade).items():
            q[_INDEX[name]] += float(offset)
        for side in ("left", "right"):
            q[_INDEX[f"shoulder_{side}_flexion"]] += x_state[_ARM]
        q[_INDEX["lumbar_pitch"]] = _lean(x_state[_ARM])
        return q

    def _aim(self, x_state: np.ndarray, p_WT: np.ndarray) -> tuple[float, float, float]:
        """Going for the tool: the base yaw that puts the tool straight ahead of the shoulder of
        side `x_state[_SIDE]` (the right one by default), the shoulder flexion that points the
        straight arm at it (with the torso's lean), and the distance (m) from the shoulder to the
        tool."""
        to_tool = p_WT[:2] - x_state[:2]
        shoulder_y = x_state[_SIDE] * self._p_shoulder[1]  # the mannequin is symmetric
        h = max(float(np.linalg.norm(to_tool)), abs(shoulder_y) + 1e-3)
        offset = math.asin(-shoulder_y / h)  # the shoulder is beside the base's axis
        lean = _lean(x_state[_ARM])
        arm = self._p_shoulder[2] - self._p_lumbar[2]
        forward = h * math.cos(offset) - arm * math.sin(lean)
        down = self._p_lumbar[2] + arm * math.cos(lean) - p_WT[2]
        yaw = math.atan2(to_tool[1], to_tool[0]) + offset
        # The arm hangs along the leaning torso: its flexion from the vertical is less the lean.
        return yaw, math.atan2(forward, down) + lean, math.hypot(forward, down)

    def _calc_body_context(self, context, value):
        q = self.joint_positions(context.get_discrete_state(self._state).get_value())
        self._body_plant.SetPositions(value.get_mutable_value().context, self._body_instance,
                                      q[self._body_order])

    def body_distance(self, context, hull: np.ndarray) -> float:
        """The smallest distance (m) of the worker's surface points to the cuboid `hull`."""
        plant_context = self._body_context.Eval(context).context
        points = [self._body_plant.EvalBodyPoseInWorld(
            plant_context, self._body_plant.get_body(BodyIndex(body))).multiply(p_B.T).T
            for body, p_B, _ in self._parts]
        return float(hull_math.distance_to_cuboid(np.vstack(points), hull).min())

    def _robot(self, context) -> tuple[np.ndarray, np.ndarray]:
        """The robot's tool point and protective cuboid in W, from its true state."""
        plant_context = self._robot_context.Eval(context).context
        R_WB, p_WB = self._kinematics.poses(plant_context)
        hull = hull_math.cuboid_from_spheres(self._spheres.centers_W(R_WB, p_WB),
                                             self._spheres.radii)
        return self._tcp.CalcPoseInWorld(plant_context).translation(), hull

    def tool_speed(self, context) -> float:
        """The tool point's speed (m/s) from the robot's true state: |J(q) v|."""
        plant, plant_context = self._robot_plant, self._robot_context.Eval(context).context
        world = plant.world_frame()
        J = plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self._tcp, np.zeros(3), world, world)
        v = self._robot_port.Eval(context)[self._robot_port.size() // 2:]
        J_robot = np.array([plant.GetVelocitiesFromArray(self._robot_instance, row) for row in J])
        return float(np.linalg.norm(J_robot @ v))

    def _lunges(self, context, x: np.ndarray, t: float) -> bool:
        """Whether a lunge worker standing outside S_p steps in now: while the tool moves (no
        still time), or once the tool has been still for its still time (`x` keeps the time the
        tool stopped)."""
        moving = self.tool_speed(context) > self._config.tool_speed
        if x[_STILL] <= 0:
            return moving
        if moving:
            x[_STILL_SINCE] = math.nan
            return False
        if math.isnan(x[_STILL_SINCE]):
            x[_STILL_SINCE] = t
        return t - x[_STILL_SINCE] >= x[_STILL]

    def _nearer_side(self, x_state: np.ndarray, p_WT: np.ndarray) -> float:
        """1 if the right shoulder is nearer to the tool (horizontally), else -1."""
        c, s = math.cos(x_state[_YAW]), math.sin(x_state[_YAW])
        lateral = -s * (p_WT[0] - x_state[_X]) + c * (p_WT[1] - x_state[_Y])  # + to the left
        return 1.0 if lateral * self._p_shoulder[1] >= 0 else -1.0

    def _initialize(self, context, discrete_state):
        discrete_state.get_mutable_vector().SetFromVector(self._initial(
            context.get_abstract_parameter(self._seed_index).get_value()))

    def _hand_points(self, plant_context, x_state: np.ndarray) -> np.ndarray:
        """The hands' surface points in W with the worker posed at `x_state`."""
        q = self.joint_positions(x_state)
        self._body_plant.SetPositions(plant_context, self._body_instance, q[self._body_order])
        hands = [(BodyIndex(body), p_B) for body, p_B, region in self._parts
                 if region is BodyRegion.HANDS] + self._tips
        return np.vstack([self._body_plant.EvalBodyPoseInWorld(
            plant_context, self._body_plant.get_body(body)).multiply(p_B.T).T
            for body, p_B in hands])

    def _limit_hands(self, x_old: np.ndarray, x_new: np.ndarray, hull: np.ndarray) -> np.ndarray:
        """`x_new` with its step from `x_old` shortened so that no hand point within 0.5 m of the
        hull moves faster than `hand_speed` (ISO 13855's hand-arm speed, within its distance)."""
        # A scratch plant Context for trial poses, made once (not state: every use sets the
        # worker's positions first, and nothing else in it changes).
        if self._scratch is None:
            self._scratch = self._body_plant.CreateDefaultContext()
        scratch = self._scratch
        before = self._hand_points(scratch, x_old)
        moving = [_X, _Y, _YAW, _V, _WALKED, _ARM]
        for _ in range(3):
            after = self._hand_points(scratch, x_new)
            if hull_math.distance_to_cuboid(after, hull).min() >= iso13855.HAND_ARM_DISTANCE:
                break
            speed = float(np.linalg.norm(after - before, axis=1).max()) / self._period
            if speed <= self._config.hand_speed:
                break
            x_new = x_new.copy()
            x_new[moving] = x_old[moving] + (x_new[moving] - x_old[moving]) * (
                0.99 * self._config.hand_speed / speed)
        return x_new

    def _update(self, context, discrete_state):
        x = context.get_discrete_state(self._state).get_value().copy()
        x_old = x.copy()
        t, dt, config = context.get_time(), self._period, self._config
        if x[_MODE] == WAIT and t >= x[_DELAY]:
            x[_MODE] = ATTACK if config.kind == "follow_tool" else APPROACH
        if x[_MODE] == WAIT:
            discrete_state.get_mutable_vector().SetFromVector(x)
            return
        p_WT, hull = self._robot(context)
        d = self.body_distance(context, hull)
        goal = 0.0
        if x[_MODE] == APPROACH:
            goal = float(self._sp_port.Eval(context)[0]) + config.margin
            if abs(d - goal) < SETTLED and math.isnan(x[_SETTLED]):
                x[_SETTLED] = t
            if not math.isnan(x[_SETTLED]) and t - x[_SETTLED] >= x[_HOLD]:
                if config.kind != "lunge":
                    x[_MODE], goal = ATTACK, 0.0
                elif self._lunges(context, x, t):
                    x[_MODE], goal, x[_SIDE] = LUNGE, 0.0, self._nearer_side(x, p_WT)
        to_tool = p_WT[:2] - x[:2]
        distance = float(np.linalg.norm(to_tool))
        heading = math.atan2(to_tool[1], to_tool[0]) if distance > 1e-6 else x[_YAW]
        error = d - goal
        aiming = x[_MODE] in (ATTACK, LUNGE) or (x[_MODE] == APPROACH and config.lead_hand)
        if aiming:
            heading, flexion, reach = self._aim(x, p_WT)
        if x[_MODE] in (ATTACK, LUNGE):
            error = reach - (self._arm_length - OVERREACH)
        wanted = math.copysign(min(config.speed, GAIN * abs(error),
                                   math.sqrt(2.0 * ACCELERATION * abs(error))), error)
        if x[_MODE] == LUNGE and error > 0:
            wanted = config.speed  # no slowing down to stop: it brakes once past its spot
        v = x[_V] + float(np.clip(wanted - x[_V], -ACCELERATION * dt, ACCELERATION * dt))
        x[_YAW] += float(np.clip(wrap_angle(heading - x[_YAW]), -TURN_RATE * dt, TURN_RATE * dt))
        step = min(v * dt, distance)
        old = x[:2].copy()
        if distance > 1e-6:
            x[:2] = _outside(x[:2] + step * to_tool / distance, KEEP_OUT)
        # The speed it really walked (the table's edge stops it).
        moved = float(np.linalg.norm(x[:2] - old))
        x[_V], x[_WALKED] = math.copysign(moved / dt, step), x[_WALKED] + moved
        if aiming:
            target = float(np.clip(flexion, 0.0, 2.6))
            rate = max(0.0, config.hand_speed - abs(v)) / self._arm_length
            x[_ARM] += float(np.clip(target - x[_ARM], -rate * dt, rate * dt))
        discrete_state.get_mutable_vector().SetFromVector(self._limit_hands(x_old, x, hull))

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _calc_position(self, context, output: BasicVector):
        output.SetFromVector(self.joint_positions(self._x(context))[self._order])

    def _calc_state(self, context, output: BasicVector):
        q = self.joint_positions(self._x(context))[self._order]
        output.SetFromVector(np.concatenate([q, np.zeros(self._n)]))

    def _calc_phase(self, context, output: BasicVector):
        output.SetFromVector([1.0 if self._x(context)[_MODE] in (ATTACK, LUNGE) else 0.0])


def _lean(arm: float) -> float:
    """The torso's forward lean (rad) going for the tool, growing with the arms' flexion."""
    return ATTACK_LEAN * min(1.0, max(0.0, arm))


def _outside(p: np.ndarray, box: tuple[float, float, float, float]) -> np.ndarray:
    """`p` (x, y) moved to the nearest edge of `box` (x_min, x_max, y_min, y_max) if inside it."""
    x_min, x_max, y_min, y_max = box
    if not (x_min < p[0] < x_max and y_min < p[1] < y_max):
        return p
    moves = [(p[0] - x_min, (x_min, p[1])), (x_max - p[0], (x_max, p[1])),
             (p[1] - y_min, (p[0], y_min)), (y_max - p[1], (p[0], y_max))]
    return np.array(min(moves, key=lambda m: m[0])[1])

