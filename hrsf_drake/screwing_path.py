"""The screwing path: joint-space waypoints from inverse kinematics, and their nominal timing.

The path is the paper's task: from home, above and onto screw 1, 2 and 3 (a dwell on each while the
screw is tightened), and back home. Each waypoint is found by inverse kinematics on the cell model:
the tool-centre point on the target with the tool's z axis against the screw frame's z (pointing into
the surface), the solution closest to the previous waypoint so that the arm moves smoothly.

Between waypoints the joints follow a cubic with zero velocity at both ends (point-to-point motion, as
a robot controller's PTP move); the duration of each segment is the shortest that keeps every joint
within the configured fractions of its velocity and acceleration limits.

Drake model code (MultibodyPlant, InverseKinematics, PiecewisePolynomial); no Diagram.
"""

from __future__ import annotations

import bisect
import dataclasses

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve
from pydrake.trajectories import PiecewisePolynomial

from hrsf_drake import cell_model
from hrsf_drake.scenario import PathConfig, RobotConfig

# Inverse kinematics tolerances: TCP position (m) and tool axis angle (rad).
IK_POSITION_TOLERANCE = 1e-4
IK_ANGLE_TOLERANCE = 1e-3
# A cubic with zero end velocities peaks at 1.5 (dq/T) in velocity and 6 (dq/T^2) in acceleration.
CUBIC_PEAK_VELOCITY = 1.5
CUBIC_PEAK_ACCELERATION = 6.0
MIN_SEGMENT_DURATION = 0.2


class PathPlanningError(RuntimeError):
    pass


@dataclasses.dataclass(frozen=True)
class Waypoint:
    name: str
    q: np.ndarray  # the robot's joint positions (rad)
    dwell: float = 0.0  # time (s) the robot rests here before moving on


@dataclasses.dataclass(frozen=True)
class ScrewingPath:
    waypoints: tuple[Waypoint, ...]
    # Durations (s) of the motion segments, waypoint i to i + 1.
    segment_durations: tuple[float, ...]

    @property
    def home(self) -> np.ndarray:
        return self.waypoints[0].q

    @property
    def total_dwell(self) -> float:
        return sum(w.dwell for w in self.waypoints)

    def knots(self) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """Times (s), positions (n x N) and names of the knots of the nominal trajectory.

        A dwell adds a second knot at the same position, `dwell` seconds later.
        """
        times, samples, names = [0.0], [self.waypoints[0].q], [self.waypoints[0].name]
        t = 0.0
        for i, waypoint in enumerate(self.waypoints):
            if i > 0:
                t += self.segment_durations[i - 1]
                times.append(t)
                samples.append(waypoint.q)
                names.append(waypoint.name)
            if waypoint.dwell > 0:
                t += waypoint.dwell
                times.append(t)
                samples.append(waypoint.q)
                names.append(waypoint.name)
        return np.array(times), np.column_stack(samples), names

    def nominal_trajectory(self, hold: float = 0.0) -> PiecewisePolynomial:
        """q(t) through every waypoint at full speed, with the dwells, zero velocity at each knot,
        then `hold` seconds at home (a PiecewisePolynomial extrapolates its last cubic beyond its
        end, so a consumer that runs past the end needs the hold)."""
        times, samples, _ = self.knots()
        if hold > 0:
            times = np.append(times, times[-1] + hold)
            samples = np.column_stack([samples, samples[:, -1]])
        return PiecewisePolynomial.CubicHermite(times, samples, np.zeros_like(samples))

    @property
    def nominal_duration(self) -> float:
        return sum(self.segment_durations) + self.total_dwell

    def geometric_path(self) -> "GeometricPath":
        """The path q(s) without its dwells, s measured in seconds of the full-speed timing, with the
        path parameters at which the robot dwells (and for how long)."""
        s_knots = np.concatenate([[0.0], np.cumsum(self.segment_durations)])
        samples = np.column_stack([w.q for w in self.waypoints])
        q_of_s = PiecewisePolynomial.CubicHermite(s_knots, samples, np.zeros_like(samples))
        dwells = tuple((float(s_knots[i]), w.dwell, w.name)
                       for i, w in enumerate(self.waypoints) if w.dwell > 0)
        names = tuple(w.name for w in self.waypoints)
        return GeometricPath(q_of_s, dwells, tuple(float(s) for s in s_knots), names,
                             samples.T.copy())


@dataclasses.dataclass(frozen=True)
class GeometricPath:
    """q(s) on s in [0, s_end]; at s_k of each dwell the robot rests for the dwell's duration."""

    q_of_s: PiecewisePolynomial
    dwells: tuple[tuple[float, float, str], ...]  # (s_k, duration s, waypoint name)
    knots: tuple[float, ...]  # s of every waypoint
    names: tuple[str, ...]  # waypoint names
    waypoints: np.ndarray  # (N, n) joint positions at the knots

    @property
    def s_end(self) -> float:
        return self.knots[-1]

    def evaluate(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q(s), q'(s), q''(s) in closed form (the same cubic as `q_of_s`, with zero slopes at the
        knots: q = q_i + dq h(u), h = 3u^2 - 2u^3, u = (s - s_i) / T_i), clamped to [0, s_end]."""
        s = min(max(s, 0.0), self.s_end)
        i = min(max(bisect.bisect_right(self.knots, s) - 1, 0), len(self.knots) - 2)
        duration = self.knots[i + 1] - self.knots[i]
        u = (s - self.knots[i]) / duration
        dq = self.waypoints[i + 1] - self.waypoints[i]
        q = self.waypoints[i] + dq * (u * u * (3.0 - 2.0 * u))
        return (q, dq * (6.0 * u * (1.0 - u) / duration),
                dq * ((6.0 - 12.0 * u) / duration ** 2))

    def waypoint_index(self, s: float) -> int:
        """The index of the last waypoint at or before s (the segment being travelled)."""
        return int(np.searchsorted(self.knots, s + 1e-12, side="right") - 1)


def segment_duration(q_from: np.ndarray, q_to: np.ndarray, velocity_limits: np.ndarray,
                     acceleration_limits: np.ndarray) -> float:
    """The shortest duration of a zero-end-velocity cubic from q_from to q_to within the limits."""
    dq = np.abs(np.asarray(q_to) - np.asarray(q_from))
    t_velocity = CUBIC_PEAK_VELOCITY * dq / velocity_limits
    t_acceleration = np.sqrt(CUBIC_PEAK_ACCELERATION * dq / acceleration_limits)
    return float(max(MIN_SEGMENT_DURATION, t_velocity.max(), t_acceleration.max()))


def solve_tcp_ik(plant: MultibodyPlant, context, *, p_WT: np.ndarray, z_W: np.ndarray,
                 q_guess: np.ndarray, name: str,
                 position_tolerance: float = IK_POSITION_TOLERANCE,
                 angle_tolerance: float = IK_ANGLE_TOLERANCE) -> np.ndarray:
    """Joint positions that put the TCP at p_WT with the tool's z axis along z_W, nearest q_guess.

    The cost pulls the solution to the edge of the tolerances nearest q_guess, so a path sampled
    finely (line_path) asks for tighter tolerances than the waypoints here."""
    tcp = plant.GetFrameByName(cell_model.TCP_FRAME)
    ik = InverseKinematics(plant, context, with_joint_limits=True)
    tol = position_tolerance
    ik.AddPositionConstraint(tcp, np.zeros(3), plant.world_frame(), p_WT - tol, p_WT + tol)
    ik.AddAngleBetweenVectorsConstraint(plant.world_frame(), z_W, tcp, np.array([0.0, 0.0, 1.0]),
                                        0.0, angle_tolerance)
    prog = ik.get_mutable_prog()
    prog.AddQuadraticErrorCost(np.eye(len(q_guess)), q_guess, ik.q())
    prog.SetInitialGuess(ik.q(), q_guess)
    result = Solve(prog)
    if not result.is_success():
        raise PathPlanningError(
            f"inverse kinematics found no joint positions for waypoint {name!r} (TCP at "
            f"{np.round(p_WT, 3).tolist()} m): is the target within the robot's reach?")
    return result.GetSolution(ik.q())


def plan_screwing_path(path: PathConfig, robot: RobotConfig) -> ScrewingPath:
    """Waypoints and segment durations of the screwing path, for `robot.model` in the cell model."""
    spec = robot.spec
    plant, _ = cell_model.make_control_plant(robot=spec)
    context = plant.CreateDefaultContext()
    home = np.asarray(spec.home if path.home is None else path.home, dtype=float)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    if len(home) != len(lower):
        raise PathPlanningError(f"path.home: {len(home)} joint positions, the robot has "
                                f"{len(lower)}")
    outside = [i + 1 for i in range(len(home)) if not lower[i] <= home[i] <= upper[i]]
    if outside:
        raise PathPlanningError(f"path.home: joints {outside} are outside their position limits")
    waypoints = [Waypoint("home", home)]
    q = home
    for screw in path.screws:
        if not plant.HasFrameNamed(screw):
            raise PathPlanningError(f"path.screws: the cell has no frame named {screw!r}")
        X_WS = plant.GetFrameByName(screw).CalcPoseInWorld(context)
        n_W = X_WS.rotation().col(2)
        above = solve_tcp_ik(plant, context, p_WT=X_WS.translation() + path.approach_height * n_W,
                             z_W=-n_W, q_guess=q, name=f"above_{screw}")
        on = solve_tcp_ik(plant, context, p_WT=X_WS.translation(), z_W=-n_W, q_guess=above,
                          name=screw)
        waypoints += [Waypoint(f"above_{screw}", above), Waypoint(screw, on, dwell=path.dwell),
                      Waypoint(f"above_{screw}", above)]
        q = above
    waypoints.append(Waypoint("home", home))
    velocity = plant.GetVelocityUpperLimits() * robot.joint_speed_fraction
    acceleration = np.array(spec.acceleration_limits) * robot.joint_acceleration_fraction
    durations = tuple(segment_duration(a.q, b.q, velocity, acceleration)
                      for a, b in zip(waypoints[:-1], waypoints[1:]))
    return ScrewingPath(tuple(waypoints), durations)
