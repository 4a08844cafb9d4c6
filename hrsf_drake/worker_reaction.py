"""How the physical worker reacts to a contact: after a human reaction delay the reaching stops and
the worker withdraws along the way they came.

A person who is touched by a robot feels it and pulls back. Helander, Karwan and Etherton ("A
Model of Human Reaction Time to Dangerous Robot Arm Movements", Proc. Human Factors Society 31st
Annual Meeting, 1987, pp. 191-195) split a reaction into perception (50 to 200 ms, shorter for a
stronger stimulus), decision and motor response. A touch needs no decision to pull back, so this
project takes the slow end of the perception time, `DEFAULT_REACTION_DELAY` = 0.2 s, for the
whole delay from the first contact to the start of the withdrawal; a later reaction is the
conservative side for the contact forces (the worker pushes longer). Then the worker's script runs
backwards at its own speed for `withdraw_time` seconds (the reaching motion undone) and the worker
holds that pose for the rest of the run (the cycle ends with the robot's collision stop).

The worker's push is bounded by the PD actuators' effort limits, the mannequin URDF's nominal
efforts times `human.physical_effort_scale` (0.1): 100 N on each horizontal axis of the whole body
(141 N diagonally), 30 N m at the trunk, 12 N m at the shoulders (20 N at the hand of a 0.6 m
arm). The whole-body figure lies inside the maximum acceptable initial push forces of industrial
workers, about 150 to 300 N by handle height, distance and frequency (Snook and Ciriello, 1991,
"The design of manual handling tasks: revised tables of maximum acceptable weights and forces",
Ergonomics 34(9); reviewed and upheld by Garg, Waters, Kapellusch and Karwowski, "Psychophysical
basis for maximum pushing and pulling forces: A review and recommendations", Int. J. Ind.
Ergonomics 44(2), 2014); a worker who reaches into a robot by mistake does not push with more.

Plain Python (no Drake).
"""

from __future__ import annotations

import math

DEFAULT_REACTION_DELAY = 0.2  # s, the slow end of Helander et al.'s perception time
DEFAULT_WITHDRAW_TIME = 0.5  # s of the script undone
TOUCH_FORCE = 1.0  # N on any region: the worker feels the contact


def script_time(t: float, touched_at: float, delay: float, withdraw_time: float
                ) -> tuple[float, float]:
    """(the script time to play at time t, the direction +1, -1 or 0 its velocities take) for a
    worker first touched at `touched_at` (NaN: never): the script runs forwards until the reaction,
    backwards for `withdraw_time` seconds, then holds."""
    if math.isnan(touched_at) or t < touched_at + delay:
        return t, 1.0
    start = touched_at + delay
    back = t - start
    if back < withdraw_time:
        return start - back, -1.0
    return start - withdraw_time, 0.0
