"""Body slots: the layout of the safety chain's per-region vectors.

The SeparationMonitor's vector ports, the VelocityLimiter's `violation` input and the logs and
reports read from them have one entry per slot: the twelve body regions in `BodyRegion` order, then
the whole body (a point that carries no region). The VelocityLimiter's `limiting_slot` output is a
slot index, or one of the two codes below that are not slots.

Plain Python: no Drake.
"""

from __future__ import annotations

from hrsf_drake.body_regions import BodyRegion

# Output slots: the twelve regions in BodyRegion order, then the whole body.
REGIONS = tuple(BodyRegion)
WHOLE_BODY = len(REGIONS)
NUM_SLOTS = WHOLE_BODY + 1
SLOT_NAMES = tuple(r.value for r in REGIONS) + ("whole_body",)

# `limiting_slot` values besides a slot index.
NO_LIMIT = -1  # no slot violates its S_p: full speed
FAIL_SAFE = -2  # the limiter failed safe: the most restrictive speed


def slot_of(region: BodyRegion | None) -> int:
    """The slot of `region`, or the whole-body slot for None."""
    return WHOLE_BODY if region is None else REGIONS.index(region)


def region_of_slot(slot: int) -> BodyRegion | None:
    """The region of `slot`, or None for the whole-body slot."""
    return None if slot == WHOLE_BODY else REGIONS[slot]
