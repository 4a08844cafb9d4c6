"""ISO 13855:2010 (2024) approach speeds and intrusion distances: the one place for their numbers.

Sources (tags of `shared/reference/reference_numbers.md`, section 3): S-L (the standard's sections 5,
6.2 and 6.3 as summarised by gt-engineering.it), S-M (SICK manuals' worked formulas), S-N (light
curtain manuals). Notation of 2010: S = K T + C.

All lengths are in metres and all times in seconds, the detection capability d included (the
standard's C = 8 (d - 14) mm is the same formula with d and C in metres).

Plain Python: no Drake.
"""

from __future__ import annotations

import math

# ISO 13855 section 5: approach speed of the body (walking), K = 1600 mm/s.
WALKING_SPEED = 1.6
# ISO 13855 section 5 / 6.2: approach speed of the hand and arm, K = 2000 mm/s, used where the
# distance computed with it is at most 500 mm.
HAND_ARM_SPEED = 2.0
HAND_ARM_DISTANCE = 0.5
# ISO 13855 section 6.2.2: floor of S computed with K = 2000 mm/s, and floor with K = 1600 mm/s.
ORTHOGONAL_MIN_DISTANCE_HAND = 0.1
ORTHOGONAL_MIN_DISTANCE_BODY = 0.5
# ISO 13855 section 6.2.2: C = 8 (d - 14 mm) for d <= 40 mm.
INTRUSION_FACTOR = 8.0
INTRUSION_NEGLIGIBLE_D = 0.014
FINGER_HAND_MAX_D = 0.040
# ISO 13855 section 6.2.3/6.2.4: d in (40, 70] mm (arm/leg) and multi-beam whole-body devices,
# C = 850 mm; a single beam, C = 1200 mm.
ARM_LEG_MAX_D = 0.070
INTRUSION_ARM = 0.85
INTRUSION_SINGLE_BEAM = 1.2
# ISO 13855 section 6.3: parallel approach (horizontal field, e.g. an area scanner),
# C = 1200 mm - 0.4 H, at least 850 mm; H at most 1000 mm; H >= 15 (d - 50 mm).
PARALLEL_C0 = 1.2
PARALLEL_C_SLOPE = 0.4
PARALLEL_C_MIN = 0.85
PARALLEL_MAX_HEIGHT = 1.0
PARALLEL_HEIGHT_FACTOR = 15.0
PARALLEL_D_OFFSET = 0.050


def human_approach_speed(separation: float = math.inf) -> float:
    """v_h (m/s) for a person at `separation` (m): 2.0 m/s within 0.5 m (hand and arm), else 1.6 m/s.

    ISO/TS 15066 5.5.4.2 states 1.6 m/s; ISO 13855's K = 2000 mm/s for distances up to 500 mm is the
    conservative choice for a hand or arm that is already close (reference section 3, "Human speed").
    """
    if math.isnan(separation):
        raise ValueError("separation is NaN")
    return HAND_ARM_SPEED if separation < HAND_ARM_DISTANCE else WALKING_SPEED


def _check_d(d: float) -> None:
    if not d > 0:
        raise ValueError(f"detection capability d must be > 0 m, got {d}")


def intrusion_distance_orthogonal(d: float, *, single_beam: bool = False) -> float:
    """C (m) for a protective field orthogonal to the approach with detection capability d (m).

    d <= 40 mm: C = 8 (d - 14 mm), not negative; 40 mm < d (arm, leg, multi-beam): 850 mm; a single
    beam: 1200 mm.
    """
    _check_d(d)
    if single_beam:
        return INTRUSION_SINGLE_BEAM
    if d <= FINGER_HAND_MAX_D:
        return max(0.0, INTRUSION_FACTOR * (d - INTRUSION_NEGLIGIBLE_D))
    return INTRUSION_ARM


def intrusion_distance_parallel(height: float) -> float:
    """C (m) for a horizontal field at height H (m) above the floor: 1200 mm - 0.4 H, >= 850 mm."""
    if not 0.0 <= height <= PARALLEL_MAX_HEIGHT:
        raise ValueError(
            f"ISO 13855 parallel approach needs 0 <= H <= {PARALLEL_MAX_HEIGHT} m, got H = {height}")
    return max(PARALLEL_C_MIN, PARALLEL_C0 - PARALLEL_C_SLOPE * height)


def parallel_detection_capability(height: float) -> float:
    """The coarsest detection capability d (m) allowed at field height H (m): d = H/15 + 50 mm."""
    intrusion_distance_parallel(height)  # validates H
    return height / PARALLEL_HEIGHT_FACTOR + PARALLEL_D_OFFSET


def parallel_min_height(d: float) -> float:
    """The lowest field height H (m) for detection capability d (m): H >= 15 (d - 50 mm), >= 0."""
    _check_d(d)
    return max(0.0, PARALLEL_HEIGHT_FACTOR * (d - PARALLEL_D_OFFSET))


def minimum_distance_orthogonal(stopping_time: float, d: float) -> float:
    """S (m) for an orthogonal field (light curtain), ISO 13855 section 6.2, d in m, T in s.

    S = 2000 mm/s T + C; if S <= 500 mm it is used (at least 100 mm), else S = 1600 mm/s T + C, at
    least 500 mm. For d > 40 mm, S = 1600 mm/s T + 850 mm.
    """
    if stopping_time < 0:
        raise ValueError(f"stopping time must be >= 0 s, got {stopping_time}")
    c = intrusion_distance_orthogonal(d)
    if d > FINGER_HAND_MAX_D:
        return WALKING_SPEED * stopping_time + c
    s = HAND_ARM_SPEED * stopping_time + c
    if s <= HAND_ARM_DISTANCE:
        return max(s, ORTHOGONAL_MIN_DISTANCE_HAND)
    return max(WALKING_SPEED * stopping_time + c, ORTHOGONAL_MIN_DISTANCE_BODY)


def minimum_distance_parallel(stopping_time: float, height: float) -> float:
    """S (m) for a horizontal field at height H (m), ISO 13855 section 6.3: S = 1600 mm/s T + C."""
    if stopping_time < 0:
        raise ValueError(f"stopping time must be >= 0 s, got {stopping_time}")
    return WALKING_SPEED * stopping_time + intrusion_distance_parallel(height)
