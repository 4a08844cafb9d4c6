"""The iiwa's collision stop as the robot does it: detection filter, threshold, reaction, braking.

The KUKA LBR iiwa measures a torque in each of its seven joints (a torque sensor behind each
gearbox) and its controller estimates the *external* joint torque from it (measured minus the
model's gravity, dynamics and friction). Sunrise's safety controller compares that estimate with a
per-axis limit ("collision detection" monitoring of the external axis torque) and, on a violation,
triggers the configured reaction, a safety stop. A real stop is therefore neither exact nor
instant; the contact study (`sims/contact_forces.py`) models the chain in four stages:

1. **Detection filter** (`filter_time_constant`): the external-torque estimate is the contact
   torque through a first-order low-pass, tau_hat' = (tau - tau_hat) / T_f. A model-based
   estimate (the momentum observer of Haddadin, De Luca, Albu-Schaeffer, "Robot Collisions: A
   Survey on Detection, Isolation, and Identification", IEEE T-RO 33(6), 2017, the DLR lineage of
   the iiwa's torque-sensing) is exactly such a filter, r = K_O / (s + K_O) tau_ext, T_f = 1/K_O;
   torque-sensor filtering adds to it. KUKA publishes only that the joint torque signals "reach
   the controller of the LBR iiwa within milliseconds" (kuka-lbr-iiwa.com, "joint torque
   sensors"); its K_O is not public. Observer-based detection on a real arm took 3-39 ms from
   contact onset in the measurements of "Fast Contact Detection via Fusion of Joint and Inertial
   Sensors for Parallel Robots in Human-Robot Collaboration" (IEEE RA-L 2025, arXiv 2505.08334;
   collisions and clamping, momentum observer up to twice their fused method). **Assumption:**
   T_f = 10 ms, inside that measured range and ten of the safety controller's 1 ms cycles;
   conservative against the exact-torque stop it replaces (T_f = 0) because a larger T_f only
   detects later, with the robot further into the body.
2. **Threshold** (`torque_limit`): 20 Nm in any joint, the paper's configuration of the iiwa's
   collision detection (Sunrise's collision-detection monitoring takes one external-torque limit
   per axis, in Nm). The filtered estimate is sampled every safety period (the study's
   `safety_period`, 1 ms: the iiwa's controller and FRI run at 1 ms, reference_numbers S-U).
3. **Reaction latency** (`detection_latency`): from the sample that sees the violation to the
   moment the drives start braking (the safety controller's evaluation cycles, its output to the
   drives). **Assumption:** 10 ms; KUKA publishes no such figure for the iiwa. ISO 13855 counts
   it in the machine's stopping time T; 10 ms is ten 1 ms cycles, longer than the two or three a
   two-channel evaluation needs, and a longer latency can only raise the force.
4. **Braking** (`stop_deceleration`): a stop of category 1 (IEC 60204-1 9.2.2: a controlled stop
   with power to the drives until standstill; ISO 10218-1 5.5.3 allows a protective stop of
   category 1 or 2; Sunrise's path-maintaining safety stop 1), the TCP braking along its path from
   the reference's speed at the stop at a constant deceleration until it stands (the robot's
   stopping overtravel, v^2 / (2 a) beyond the latency's v T). **Assumption:** 3 m/s^2 along the
   path. KUKA's stopping distances for the iiwa (its specification, per ISO 10218-1 Annex B) are
   not public here; the Drake iiwa14 model's joint acceleration limits (8.6 rad/s^2 in A1, A2,
   reference_numbers 4.2) give 5-7 m/s^2 at the TCP's 0.6-0.8 m lever, and a comparable
   collaborative arm's published STOP 1 time (Pilz PRBT: 235 ms from maximum speed) gives about
   that much too. Half of it is conservative: a gentler stop travels further into the body.

What this does not model: the iiwa's own compliance and the specimen's recoil during the braking
(both are in the simulation: the plant and the controller), a torque-estimate error (the
estimate is unbiased here), and the robot releasing its brakes after the stop (a category 1 stop
holds; a clamped region stays clamped at the force of the standstill).

**The reaction after the stop** (`CollisionReactionConfig`, scenario field
`safety.collision_reaction`, applied by `systems/collision_reaction.py` in the screwing study's
physical-worker Diagram). Haddadin, Albu-Schaeffer, De Luca, Hirzinger, "Collision detection and
reaction: A contribution to safe physical human-robot interaction", IROS 2008, compared the
reactions a torque-sensing arm (the DLR LWR III, the iiwa's ancestor) can take once it detects a
collision: a stop, a switch to torque control with gravity compensation (zero gravity), a reflex
in torque and a reflex in admittance that move the arm along the estimated external joint torque,
away from the collision. A rigid stop keeps a clamped body region clamped; the other reactions let
it go. No reaction that starts at the stop changes an impact's peak a few milliseconds later
(the contact scenario's 249 N on the skull, 5 ms after the stop: 245 N compliant, 249 N retract);
they act on the clamp that follows. The kinds here (`kind`):

- `rigid_hold`: the stop of 1.-4., then the measured pose of the stop held by the stiff joint
  controller (a category 1 stop that holds; the behaviour before the kinds existed, and no longer
  the default: `CollisionReactionConfig.kind`).
- `compliant_hold`: after the stop the controller's stiffness and damping drop to
  `compliant_stiffness` k_c (1/s^2: commanded joint acceleration per rad) and `compliant_damping`
  d_c (1/s), gravity still compensated: commanded acceleration k_c (q_stop - q) - d_c v, so the
  joint torque is M(q) (k_c (q_stop - q) - d_c v) + gravity and Coriolis terms. Haddadin 2008's
  zero-gravity reaction is k_c = d_c = 0; KUKA's iiwa offers such a compliant mode as its joint
  and Cartesian "impedance control" (Sunrise.OS), and hand guiding. A force F at a contact point
  of reflected mass m (1 / (u^T J M^-1 J^T u), 6.5 kg in a pose measured in
  ../shared/DRAKE_NOTES.md) meets a Cartesian stiffness m k_c and damping m d_c. **Defaults:**
  k_c = 25 1/s^2 and d_c = 100 1/s (overdamped, an admittance-like yield): about 160 N/m and
  650 N s/m at 6.5 kg, so a worker's sustained push of 30 N moves the robot at about 5 cm/s,
  towards a deflection of about 0.18 m; the stiffness brings the arm back towards q_stop and keeps
  it from drifting (the model's gravity compensation is exact here; a real one is not, which is
  why Sunrise's impedance modes keep a stiffness). The damping is high on purpose: on the contact
  scenario (no_safety, seed 0) d_c = 10 (critical) let the head's impact fling the light arm away
  at 4 rad/s and the worker, still reaching, met it again harder (87 N on the skull, 77 N on the
  face, against 75 N after the rigid hold's impact), while d_c = 100 gave 60 N.
- `retract` (a reflex): after the stop the robot moves its joints along delta = tau_ext / |tau_ext|,
  tau_ext the external joint torque sampled when the stop latches, then holds the retracted pose
  rigidly. Since tau_ext = J_c^T F_c (F_c the contact force on the robot), a joint step along it
  moves the contact point by J_c J_c^T F_c, whose component along F_c is |J_c^T F_c|^2 >= 0: along
  the force the person exerts on the robot, i.e. away from the person (Haddadin 2008's reflex
  reactions move along the same torque). A joint step dq moves any robot point by at most
  sum_i |dq_i| r_i <= reach |dq|_1 (r_i the point's lever about joint i's axis, reach an upper
  bound of them all), so the step is scaled to |dq|_1 = `retract_distance` / reach: no robot
  point moves more than `retract_distance`. It is executed as a cosine ramp whose fastest point
  stays below `retract_speed` (duration pi d / (2 v)). **Defaults:** 0.05 m, a few centimetres
  (the issue's choice), at 0.25 m/s (a 0.31 s ramp), the reduced speed of
  ISO 10218-1: the ramp's first tens of milliseconds move the robot by millimetres only, so a
  slower ramp does less inside a clamp that lasts a few hundred ms (contact scenario, no_safety,
  seed 0: 74.9 N at 0.1 m/s, 72.4 N at 0.25 m/s, 75.4 N for the rigid hold, after the impact).
  Freeing a clamped person is a requirement of the collaborative standards: ISO/TS 15066
  (5.5.5.4, as the issue cites it) and ISO 10218-1:2025 ask that a person trapped by a power-and-force-limited robot can be freed (clause numbers as cited in the
  issue, not checked against the standards' text here); collaborative arms implement it as a
  reflex or a release (Franka's arms stop in a "reflex" on a collision threshold and can be
  hand-guided; UR's e-Series offer brake release and a backdrive mode).

Plain Python and numpy (no Drake).
"""

import dataclasses
import math

import numpy as np

from hrsf_drake.config_loading import require

# The values above, in one place (the defaults of CollisionStopConfig).
PAPER_TORQUE_LIMIT = 20.0  # N m, the paper's iiwa collision detection
ASSUMED_FILTER_TIME_CONSTANT = 0.010  # s, see 1. above
ASSUMED_DETECTION_LATENCY = 0.010  # s, see 3. above
ASSUMED_STOP_DECELERATION = 3.0  # m/s^2 along the path, see 4. above


@dataclasses.dataclass
class CollisionStopConfig:
    """The robot's collision stop (module docstring: each value, its source or why it is assumed).

    `filter_time_constant` 0, `detection_latency` 0 and `stop_deceleration` 0 give the idealized
    stop of the earlier study: exact contact torques, a stop at the sample that sees them, and the
    reference held at once."""

    # Stop when the filtered external torque exceeds this in any joint (N m).
    torque_limit: float = PAPER_TORQUE_LIMIT
    # The first-order detection filter of the external-torque estimate (s); 0: exact torques.
    filter_time_constant: float = ASSUMED_FILTER_TIME_CONSTANT
    # From the sample that detects to the start of the braking (s).
    detection_latency: float = ASSUMED_DETECTION_LATENCY
    # The TCP's deceleration along the path once braking (m/s^2); 0 holds the reference at once.
    stop_deceleration: float = ASSUMED_STOP_DECELERATION

    def validate(self):
        require(_finite(self.torque_limit) and 0 < self.torque_limit <= 1000, "torque_limit",
                f"must be in (0, 1000] N m, got {self.torque_limit}")
        for name, hi in (("filter_time_constant", 1.0), ("detection_latency", 1.0),
                         ("stop_deceleration", 1000.0)):
            value = getattr(self, name)
            require(_finite(value) and 0 <= value <= hi, name,
                    f"must be in [0, {hi:g}], got {value}")

    def overtravel(self, speed: float) -> float:
        """The TCP's travel (m) from the detecting sample until it stands, from `speed` (m/s), in
        free space: v T_latency + v^2 / (2 a) (the filter's delay comes before the detection)."""
        braking = 0.0 if self.stop_deceleration <= 0 else speed ** 2 / (2 * self.stop_deceleration)
        return speed * self.detection_latency + braking

    def describe(self) -> str:
        return (f"collision stop {self.torque_limit:g} Nm on the external torque through a "
                f"{self.filter_time_constant * 1e3:g} ms first-order filter, "
                f"{self.detection_latency * 1e3:g} ms to braking, stop category 1 at "
                f"{self.stop_deceleration:g} m/s^2 along the path")


REACTION_KINDS = ("rigid_hold", "compliant_hold", "retract")
# The defaults of CollisionReactionConfig (the module docstring says why).
COMPLIANT_STIFFNESS = 25.0  # 1/s^2
COMPLIANT_DAMPING = 100.0  # 1/s, overdamped (critical for 25 1/s^2 is 10)
RETRACT_DISTANCE = 0.05  # m
RETRACT_SPEED = 0.25  # m/s, ISO 10218-1's reduced speed


@dataclasses.dataclass
class CollisionReactionConfig:
    """What the robot does once its collision stop has latched (module docstring: the kinds,
    their sources and the defaults)."""

    # One of REACTION_KINDS: "rigid_hold", "compliant_hold" or "retract". The default is the one
    # the contact table picks (README "Contacts in the loop", both contact workers, every
    # approach): in its hold the rigid robot moves into the skull that the worker pressed on it
    # (above Table A.2's pressure) and it never lets a pinned hand go; the retraction lets the
    # hand go sooner but also moves into the skull in its hold; the compliant hold does neither.
    kind: str = "compliant_hold"
    # compliant_hold: commanded joint acceleration per rad of deflection from the stop pose (1/s^2).
    compliant_stiffness: float = COMPLIANT_STIFFNESS
    # compliant_hold: commanded joint acceleration per rad/s of joint velocity (1/s).
    compliant_damping: float = COMPLIANT_DAMPING
    # retract: no robot point moves further than this (m).
    retract_distance: float = RETRACT_DISTANCE
    # retract: no robot point moves faster than this during the retraction (m/s).
    retract_speed: float = RETRACT_SPEED

    def validate(self):
        require(self.kind in REACTION_KINDS, "kind",
                f"must be one of {REACTION_KINDS}, got {self.kind!r}")
        for name, hi in (("compliant_stiffness", 1000.0), ("compliant_damping", 1000.0)):
            value = getattr(self, name)
            require(_finite(value) and 0 <= value <= hi, name,
                    f"must be in [0, {hi:g}], got {value}")
        require(_finite(self.retract_distance) and 0 < self.retract_distance <= 0.2,
                "retract_distance", f"must be in (0, 0.2] m, got {self.retract_distance}")
        require(_finite(self.retract_speed) and 0 < self.retract_speed <= 0.25, "retract_speed",
                f"must be in (0, 0.25] m/s (ISO 10218-1 reduced speed), got {self.retract_speed}")

    def describe(self) -> str:
        if self.kind == "compliant_hold":
            return (f"compliant hold after the stop ({self.compliant_stiffness:g} 1/s^2, "
                    f"{self.compliant_damping:g} 1/s, gravity compensated)")
        if self.kind == "retract":
            return (f"retract {self.retract_distance * 1e3:g} mm along the external torque at "
                    f"<= {self.retract_speed:g} m/s after the stop, then hold")
        return "rigid hold of the stop pose"


def compliant_reference(q: np.ndarray, v: np.ndarray, q_stop: np.ndarray, kp: np.ndarray,
                        kd: np.ndarray, stiffness: float, damping: float):
    """The desired state [q_d, v_d] that makes a PD + inverse-dynamics controller of gains kp, kd
    (commanded acceleration kp (q_d - q) + kd (v_d - v), no feed-forward) command
    `stiffness` (q_stop - q) - `damping` v: q_d = q + (k_c / kp)(q_stop - q), v_d = v (1 - d_c / kd)."""
    q, v, q_stop = (np.asarray(x, dtype=float) for x in (q, v, q_stop))
    return q + (stiffness / kp) * (q_stop - q), v * (1.0 - damping / kd)


def retract_step(external_torque: np.ndarray, distance: float, reach: float) -> np.ndarray:
    """The joint step dq along tau_ext with |dq|_1 = distance / reach (no robot point moves more
    than `distance` if `reach` bounds every point's lever about every joint axis); zero if the
    torque is zero."""
    tau = np.asarray(external_torque, dtype=float)
    norm = float(np.sum(np.abs(tau)))
    if not norm > 0:
        return np.zeros_like(tau)
    return tau * (distance / (reach * norm))


def retract_duration(distance: float, speed: float) -> float:
    """The cosine ramp's duration (s) whose peak speed, pi d / (2 T), equals `speed`."""
    return math.pi * distance / (2.0 * speed)


def retract_profile(elapsed: float, duration: float) -> tuple[float, float, float]:
    """The ramp s(t) = (1 - cos(pi t / T)) / 2 from 0 to 1 over T and its first two derivatives,
    at `elapsed` seconds from its start (0 before, 1 after)."""
    if elapsed <= 0:
        return 0.0, 0.0, 0.0
    if elapsed >= duration:
        return 1.0, 0.0, 0.0
    w = math.pi / duration
    return (0.5 * (1.0 - math.cos(w * elapsed)), 0.5 * w * math.sin(w * elapsed),
            0.5 * w * w * math.cos(w * elapsed))


def filter_gain(period: float, time_constant: float) -> float:
    """The gain alpha of the first-order filter sampled every `period` s, y += alpha (u - y)
    (the exact discretization of tau_hat' = (tau - tau_hat) / T_f for a held input); 1 when the
    time constant is 0."""
    if time_constant <= 0:
        return 1.0
    return 1.0 - math.exp(-period / time_constant)


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)
