"""A straight line of the tool-centre point as a joint-space path q(s), and speed profiles along it.

The contact experiments drive the iiwa's TCP along a straight Cartesian line at a commanded speed,
as a robot controller's linear (LIN) move does. The line is solved once by inverse kinematics at
points `spacing` apart (the tool's z axis along the line, as the tool points into the contact), and
q(s) is a cubic spline through them with continuous second derivatives, with s the arc length along
the line (m). A time law s(t) then gives the joint reference q(s), q'(s) s_dot and the feed-forward
acceleration q''(s) s_dot^2 + q'(s) s_ddot.

`TrapezoidProfile` is the nominal time law: from rest, a constant acceleration up to the commanded
speed, a cruise, a constant deceleration to rest at the end. `braking` is the time law after a stop.

Drake model code (MultibodyPlant, InverseKinematics, PiecewisePolynomial); no Diagram.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.trajectories import PiecewisePolynomial

from hrsf_drake import cell_model
from hrsf_drake.screwing_path import solve_tcp_ik

DEFAULT_SPACING = 0.005  # m between inverse-kinematics samples
# The samples' tolerances: the IK cost pulls each sample to the edge of its tolerance box nearest
# the previous sample, and over a 5 mm spacing 0.1 mm of that is a 4 % error of the TCP speed.
POSITION_TOLERANCE = 1e-7  # m
ANGLE_TOLERANCE = 1e-6  # rad


@dataclasses.dataclass(frozen=True)
class LinePath:
    """The TCP on the line p(s) = p_start + s * direction, s in [0, length], as joint positions."""

    p_start: np.ndarray  # m, world frame
    direction: np.ndarray  # unit vector, world frame
    length: float  # m
    q_of_s: PiecewisePolynomial  # 7 x 1, s in [0, length]

    def point(self, s: float) -> np.ndarray:
        return self.p_start + s * self.direction

    def _clamped(self, s: float) -> float:
        return min(max(float(s), 0.0), self.length)

    def q(self, s: float) -> np.ndarray:
        return self.q_of_s.value(self._clamped(s)).ravel()

    def dq_ds(self, s: float) -> np.ndarray:
        return self.q_of_s.EvalDerivative(self._clamped(s), 1).ravel()

    def d2q_ds2(self, s: float) -> np.ndarray:
        return self.q_of_s.EvalDerivative(self._clamped(s), 2).ravel()

    def s_of_point(self, p_W) -> float:
        """The arc length of the point of the line nearest to `p_W`."""
        return float(np.dot(np.asarray(p_W, dtype=float) - self.p_start, self.direction))


def plan_line_path(plant: MultibodyPlant, *, p_start, direction, length: float, q_guess,
                   spacing: float = DEFAULT_SPACING, name: str = "line") -> LinePath:
    """Solves the TCP line from `p_start` along `direction` for `length` metres, with the tool's z
    axis along `direction`, each sample nearest the previous one (starting from `q_guess`).

    Args:
        plant: a finalized plant of the robot and the cell (`cell_model.make_control_plant()`).

    Raises:
        PathPlanningError: where a sample is out of reach.
    """
    if not (math.isfinite(length) and length > 0):
        raise ValueError(f"line length must be > 0 m, got {length}")
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be > 0 m, got {spacing}")
    u = np.asarray(direction, dtype=float)
    u = u / np.linalg.norm(u)
    p0 = np.asarray(p_start, dtype=float)
    context = plant.CreateDefaultContext()
    n = max(2, int(math.ceil(length / spacing)) + 1)
    s_samples = np.linspace(0.0, length, n)
    q = np.asarray(q_guess, dtype=float)
    samples = []
    for i, s in enumerate(s_samples):
        q = solve_tcp_ik(plant, context, p_WT=p0 + s * u, z_W=u, q_guess=q, name=f"{name}[{i}]",
                         position_tolerance=POSITION_TOLERANCE, angle_tolerance=ANGLE_TOLERANCE)
        samples.append(q)
    q_of_s = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        s_samples, np.column_stack(samples), periodic_end_condition=False)
    return LinePath(p_start=p0, direction=u, length=float(length), q_of_s=q_of_s)


def tcp_jacobian(plant: MultibodyPlant, context) -> np.ndarray:
    """The translational Jacobian (3 x nv) of the TCP point with respect to v, world frame."""
    from pydrake.multibody.tree import JacobianWrtVariable

    tcp = plant.GetFrameByName(cell_model.TCP_FRAME)
    return plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, tcp, np.zeros(3), plant.world_frame(), plant.world_frame())


def reflected_mass(plant: MultibodyPlant, context, direction) -> float:
    """The robot's effective mass at the TCP along `direction`, 1 / (u^T J M^-1 J^T u) (kg).

    This is the mass that a contact at the TCP pushing along u feels (the ISO simplification is
    M/2 + m_L). `plant` and `context` are the robot's (e.g. the control plant) at the pose.
    """
    u = np.asarray(direction, dtype=float)
    u = u / np.linalg.norm(u)
    J = tcp_jacobian(plant, context)
    M = plant.CalcMassMatrix(context)
    inverse_mass = float(u @ J @ np.linalg.solve(M, J.T) @ u)
    return 1.0 / inverse_mass


@dataclasses.dataclass(frozen=True)
class TrapezoidProfile:
    """s(t) from rest at s0 to rest at s1 > s0: accelerate at `acceleration` to `speed`, cruise,
    decelerate. If the distance is too short to reach `speed`, the profile is triangular."""

    s0: float
    s1: float
    speed: float  # m/s
    acceleration: float  # m/s^2

    def __post_init__(self):
        if not self.s1 > self.s0:
            raise ValueError(f"profile end s1={self.s1} must be beyond its start s0={self.s0}")
        for name in ("speed", "acceleration"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"profile {name} must be > 0, got {value}")

    @functools.cached_property
    def peak_speed(self) -> float:
        return min(self.speed, math.sqrt(self.acceleration * (self.s1 - self.s0)))

    @functools.cached_property
    def ramp_time(self) -> float:
        return self.peak_speed / self.acceleration

    @functools.cached_property
    def ramp_distance(self) -> float:
        return 0.5 * self.peak_speed * self.ramp_time

    @functools.cached_property
    def cruise_time(self) -> float:
        return (self.s1 - self.s0 - 2.0 * self.ramp_distance) / self.peak_speed

    @functools.cached_property
    def duration(self) -> float:
        return 2.0 * self.ramp_time + self.cruise_time

    def at(self, t: float) -> tuple[float, float, float]:
        """(s, s_dot, s_ddot) at time t (rest at s0 before 0, at s1 after the end)."""
        a, v = self.acceleration, self.peak_speed
        t_ramp, t_cruise = self.ramp_time, self.cruise_time
        if t <= 0.0:
            return self.s0, 0.0, 0.0
        if t < t_ramp:
            return self.s0 + 0.5 * a * t * t, a * t, a
        if t < t_ramp + t_cruise:
            return self.s0 + self.ramp_distance + v * (t - t_ramp), v, 0.0
        if t < self.duration:
            tau = self.duration - t
            return self.s1 - 0.5 * a * tau * tau, a * tau, -a
        return self.s1, 0.0, 0.0

    def time_at(self, s: float) -> float:
        """The first time the profile reaches arc length `s` (s0 <= s <= s1)."""
        if not self.s0 <= s <= self.s1:
            raise ValueError(f"s={s} is outside the profile [{self.s0}, {self.s1}]")
        a, v = self.acceleration, self.peak_speed
        d = s - self.s0
        if d <= self.ramp_distance:
            return math.sqrt(2.0 * d / a)
        if d <= self.ramp_distance + v * self.cruise_time:
            return self.ramp_time + (d - self.ramp_distance) / v
        return self.duration - math.sqrt(2.0 * (self.s1 - s) / a)


def braking(s_stop: float, speed_stop: float, deceleration: float,
            elapsed: float) -> tuple[float, float, float]:
    """(s, s_dot, s_ddot) `elapsed` seconds after a stop at (s_stop, speed_stop).

    `deceleration` > 0 brakes along the path at that rate (m/s^2) to rest; 0 holds at once (the
    reference stands still at s_stop and the drives brake as hard as the controller makes them).
    """
    if deceleration <= 0.0 or speed_stop <= 0.0:
        return s_stop, 0.0, 0.0
    t_end = speed_stop / deceleration
    tau = min(max(elapsed, 0.0), t_end)
    s = s_stop + speed_stop * tau - 0.5 * deceleration * tau * tau
    moving = elapsed < t_end
    return s, speed_stop - deceleration * tau, -deceleration if moving else 0.0
