"""Defects a real implementation of the HRSF could have, for showing that the judge catches them.

Each `Mutation` is one defect, injected by the screwing Diagram's builder (`diagrams/hrsf_screwing.py`,
argument `mutation`) into an otherwise unchanged system. A mutation test (`tests/test_mutations.py`,
`sims/mutations.py`) runs the mutated system on the adversarial workers and asks the approach-independent judge
(`hrsf_drake/judge.py`) whether it saw the defect; the unmutated system must show zero in the same episodes.

- hidden latency: an extra, unaccounted delay in the safety PLC's path (S_p does not know of it), as a fraction
  of the approach's t_Lat-Max or in seconds;
- a term of S_p dropped (S_h, S_r, S_s, C, Z_d or Z_r), or Z_d halved: the SeparationMonitor's S_p with that term
  scaled;
- NO_PERSON taken as clear: the presence logic switched off (a frame without a person is trusted as "nobody");
- a liberal exit: the presence tracker takes a person as gone when last seen within v_h dt + Z_d of the edge (the
  error's tail on the wrong side; the defect the 20-seed matrix found);
- region labels swapped: the perception output's hands and thighs exchanged (the limiter applies the wrong
  region's z_dot_max); `swap_size` bounds what it can take from the margins;
- the limiter bypassed: the robot always gets its full speed;
- stale frames accepted: the limiter's staleness check switched off.

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import math

from hrsf_drake import iso13855
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.ssm import TERM_NAMES

# A region that enters S_p ahead of a neighbour, with the most it leads by (m): the hand leads the
# lower arm by the hand's length, wrist to fingertip, 0.19 m (0.108 H; models/mannequin/
# make_mannequin.py, HAND_SEMI_AXES).
LEADS: dict[BodyRegion, tuple[BodyRegion, float]] = {
    BodyRegion.HANDS: (BodyRegion.LOWER_ARMS, 0.19),
}


@dataclasses.dataclass(frozen=True)
class Mutation:
    name: str
    description: str
    # Extra, unaccounted delay in the PLC path: a fraction of the approach's t_Lat-Max plus seconds.
    hidden_latency_fraction: float = 0.0
    hidden_latency: float = 0.0
    # S_p terms scaled (term name -> factor): 0 drops the term.
    term_factors: tuple[tuple[str, float], ...] = ()
    # The presence logic off: NO_PERSON frames and missing regions are trusted.
    no_person_clear: bool = False
    # The presence tracker's exit margin v_h dt + Z_d instead of v_h dt - Z_d.
    liberal_exit: bool = False
    # Two regions whose labels the perception output exchanges.
    swapped_regions: tuple[BodyRegion, BodyRegion] | None = None
    bypass_limiter: bool = False
    accept_stale: bool = False

    def __post_init__(self):
        for term, factor in self.term_factors:
            if term not in TERM_NAMES:
                raise ValueError(f"mutation {self.name!r}: unknown S_p term {term!r}; expected one "
                                 f"of {list(TERM_NAMES)}")
            if not factor >= 0:
                raise ValueError(f"mutation {self.name!r}: factor of {term} must be >= 0")
        if self.hidden_latency < 0 or self.hidden_latency_fraction < 0:
            raise ValueError(f"mutation {self.name!r}: hidden latency must be >= 0")

    @property
    def factors(self) -> dict[str, float]:
        return dict(self.term_factors)

    def extra_latency(self, max_latency: float) -> float:
        """The hidden delay (s) for an approach whose t_Lat-Max is `max_latency`."""
        return self.hidden_latency_fraction * max_latency + self.hidden_latency


NO_MUTATION = Mutation("none", "the system as built")

_TERM_TITLES = {"s_h": "S_h", "s_r": "S_r", "s_s": "S_s", "c": "C", "z_d": "Z_d", "z_r": "Z_r"}

MUTATIONS: dict[str, Mutation] = {m.name: m for m in (
    Mutation("latency_plus_20pct", "hidden latency +20 % of t_Lat-Max in the PLC path",
             hidden_latency_fraction=0.2),
    Mutation("latency_plus_0.5s", "hidden latency +0.5 s in the PLC path", hidden_latency=0.5),
    *(Mutation(f"drop_{term}", f"{_TERM_TITLES[term]} dropped from S_p",
               term_factors=((term, 0.0),)) for term in TERM_NAMES),
    Mutation("z_d_halved", "Z_d halved", term_factors=(("z_d", 0.5),)),
    Mutation("no_person_clear", "NO_PERSON taken as clear (presence logic off)",
             no_person_clear=True),
    Mutation("liberal_exit", "exit taken within v_h dt + Z_d of the edge (error tail ignored)",
             liberal_exit=True),
    Mutation("swap_hands_thighs", "region labels swapped: hands <-> thighs",
             swapped_regions=(BodyRegion.HANDS, BodyRegion.THIGHS)),
    Mutation("limiter_bypassed", "the speed limiter bypassed (always full speed)",
             bypass_limiter=True),
    Mutation("stale_frames_accepted", "stale perception frames accepted (no age check)",
             accept_stale=True),
)}


def swap_size(slots: dict[str, dict[str, float]], a: BodyRegion, b: BodyRegion) -> float:
    """The most (m) that exchanging the labels of regions `a` and `b` can take from the judge's
    margins, from each slot's configured `z` (z_dot_max, m/s), `t_s` (T_s, s) and `s_p` (far S_p,
    m) by region name; math.inf where it has no bound.

    For each direction (x's points labelled y): x is found inside S_p later by
    max(0, S_p,x - S_p,y); where y's z_dot_max is higher than x's, the robot keeps y's cap while x
    is the only region inside S_p. That lasts until x's neighbour (`LEADS`; the swap leaves it
    alone, and its z_dot_max must be at most x's) crosses S_p too, at most lead / v_hand later
    (ISO 13855's hand-arm speed), plus the longer braking down to x's speed (T_s,x - T_s,y): a
    worker at v_h and the robot at y's cap close by (v_h + z_y) times that. Without a neighbour
    that bounds it, the higher cap can last: no bound."""
    sizes = []
    for x, y in ((a, b), (b, a)):
        sx, sy = slots[x.value], slots[y.value]
        size = max(0.0, sx["s_p"] - sy["s_p"])
        if sy["z"] > sx["z"]:
            if x not in LEADS or slots[LEADS[x][0].value]["z"] > sx["z"]:
                return math.inf
            dt = LEADS[x][1] / iso13855.HAND_ARM_SPEED + max(0.0, sx["t_s"] - sy["t_s"])
            size += (iso13855.WALKING_SPEED + sy["z"]) * dt
        sizes.append(size)
    return max(sizes)


def mutation_by_name(name: str) -> Mutation:
    try:
        return MUTATIONS[name]
    except KeyError:
        raise ValueError(f"unknown mutation {name!r}; expected one of {list(MUTATIONS)}") from None
