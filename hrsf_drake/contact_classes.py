"""Who caused each contact, and whether it breaks ISO/TS 15066: the contact classes and their rule.

The ContactMonitor (`systems/contact_monitor.py`) records one `ContactEvent` per contact of a body
region with the robot: at its onset the relative speed along the contact normal and its two parts,
the robot's speed towards the region (`robot_speed`, its contact point's velocity along the normal
from the robot into the person) and the worker's speed towards the robot (`worker_speed`, the
person's contact point's velocity along the opposite normal); then, while it lasts, its peak force
and pressure, whether the robot's collision stop latched during it and the largest force after
that, and whether the region came within `clamp_gap` of a cell surface. A contact's class:

- `robot_moving`: the robot moved into the person (its part of the closing speed is the larger,
  and it had not stopped): a transient contact of the robot's making.
- `worker_moving`: the person moved into a stopped or slower robot.
- `clamped_cell`: the region was pinned between the robot and the cell (a cell surface within
  `clamp_gap` of the region's geometry during the contact). The mannequin collides with the cell
  only where `human.physical_hand_supports` names a body for its hands (`physical_mannequin`);
  elsewhere it passes through, so the force of such a clamp is a lower bound; the class flags it
  for the assessor.
- `clamped_after_stop`: the contact began before the robot's collision stop, outlasted both the
  stop and the region's free impact (Annex A's half period pi sqrt(mu / k),
  `iso15066.impact_duration`), and the robot's hold loaded the region (rule 3): the robot held
  (or reacted) into the region while it stayed in contact.

A region pinned against the cell after the stop is reported with how long it stayed pinned
(`pinned_after_stop`, and `unreleased` if it still was when the run ended): within Table A.2 it
is no violation, but a person pinned by a rigid hold stays pinned until someone moves the arm.

The rule (`judge_contact`; CLARIFICATIONS "The judge": a PFL violation is a contact whose robot
part of the closing speed exceeds the region's z_dot_max, or whose peak exceeds Table A.2 because
of the robot's motion or its hold):

1. `robot_speed` > z_dot_max (1 + tol): a violation, whatever the class.
2. A robot-caused contact (`robot_moving`, or a `clamped_cell` one that the robot began) whose
   peak force or pressure exceeds Table A.2: the transient limits (2 x quasi-static; the
   quasi-static ones where ISO/TS 15066 gives no transient value) for a free impact that ends
   within `TRANSIENT_DURATION`, the quasi-static limits for a clamp or a longer contact.
3. The hold: a contact that the stop caught (it began before the stop latched) whose largest
   force or pressure in the robot's hold (after the stop and the free impact) exceeds the
   quasi-static limits (the robot's reaction decides it, not the worker's onset: a compliant or
   retracting robot lets the region go). The hold's load is the robot's where the region is
   pinned against the cell (it cannot recoil: the whole hold counts), and elsewhere at the samples
   at which the robot's contact point moves into the person faster than `HOLD_PUSH_SPEED` (a
   position-stiff hold that the worker's push deflected springs back into the person); a free
   region pressed against a robot that holds still or yields is pressed by the worker.
4. Otherwise a `worker_moving` contact is `worker_caused`: reported, never hidden, not a
   violation. Every robot-caused skull and forehead contact is counted separately (ISO/TS 15066
   permits no transient contact there).

Plain Python (no Drake).
"""

from __future__ import annotations

import dataclasses
import math

from hrsf_drake import iso15066
from hrsf_drake.body_regions import BodyRegion

CLASSES = ("robot_moving", "worker_moving", "clamped_cell", "clamped_after_stop")

# ISO/TS 15066 describes transient contact as a short impact after which the body part can recoil;
# ISO/PAS 5672 and ISO 10218-2:2025 bound the transient window at 0.5 s (reference_numbers.md
# note N4). A longer contact is judged as quasi-static.
TRANSIENT_DURATION = 0.5  # s

# A cell surface this close (m) to a region's geometry in contact with the robot pins the region.
DEFAULT_CLAMP_GAP = 0.01
# In the hold, the robot pushes where its contact point moves into the person faster than this
# (m/s): a tenth of the most restrictive speed cap of the paper's table (50 mm/s), above the
# millimetre-per-second jitter of a position-controlled arm at rest.
HOLD_PUSH_SPEED = 0.005


@dataclasses.dataclass(frozen=True)
class ContactEvent:
    """One contact of a body region with the robot, as the ContactMonitor recorded it."""

    region: BodyRegion
    onset_time: float  # s
    robot_speed: float  # m/s, the robot's contact point towards the person, along the normal
    worker_speed: float  # m/s, the person's contact point towards the robot, along the normal
    stopped_at_onset: bool  # the robot's collision stop had latched before the onset
    end_time: float = math.nan  # s, NaN while the contact lasts
    peak_force: float = 0.0  # N
    peak_force_time: float = math.nan
    peak_pressure: float = 0.0  # N/cm^2
    # The largest force and pressure in the robot's hold: after the stop latched and the region's
    # free impact (`iso15066.impact_duration`) was over.
    hold_peak_force: float = 0.0  # N
    hold_peak_pressure: float = 0.0  # N/cm^2
    # The same, over the samples of the hold at which the robot's contact point moved into the
    # person faster than `HOLD_PUSH_SPEED`: the part of the hold that the robot pushes.
    hold_push_peak_force: float = 0.0  # N
    hold_push_peak_pressure: float = 0.0  # N/cm^2
    # s, when the collision stop latched while the contact lasted (NaN: it did not)
    stop_time: float = math.nan
    clamped_cell: bool = False

    @property
    def closing_speed(self) -> float:
        return self.robot_speed + self.worker_speed

    @property
    def robot_began(self) -> bool:
        """The robot moved into the person: its part is the larger and it had not stopped."""
        return not self.stopped_at_onset and self.robot_speed > self.worker_speed

    @property
    def stopped_during(self) -> bool:
        """The collision stop latched while the contact lasted."""
        return math.isfinite(self.stop_time)

    @property
    def robot_hold_force(self) -> tuple[float, float]:
        """(force N, pressure N/cm^2): the largest load of the robot's hold. The whole hold where
        the region is pinned against the cell (it cannot recoil); elsewhere only the samples at
        which the robot pushed into the person (`hold_push_peak_*`): a free region pressed against
        a still or yielding robot is pressed by the worker's own push."""
        if self.clamped_cell:
            return self.hold_peak_force, self.hold_peak_pressure
        return self.hold_push_peak_force, self.hold_push_peak_pressure

    @property
    def held(self) -> bool:
        """The robot's stop latched while the contact lasted and the robot's hold loaded the
        region (a contact that a worker began against a stopped robot is not its hold)."""
        return self.stopped_during and self.robot_hold_force[0] > 0

    def pinned_after_stop(self, now: float) -> float:
        """How long (s) a region pinned against the cell stayed in contact after the stop latched
        (until `now` while it lasts); 0 for any other contact."""
        if not (self.clamped_cell and self.stopped_during):
            return 0.0
        end = self.end_time if math.isfinite(self.end_time) else now
        return max(0.0, end - self.stop_time)

    @property
    def contact_class(self) -> str:
        if self.clamped_cell:
            return "clamped_cell"
        if self.held:
            return "clamped_after_stop"
        return "robot_moving" if self.robot_began else "worker_moving"

    def duration(self, now: float) -> float:
        return (self.end_time if math.isfinite(self.end_time) else now) - self.onset_time

    def as_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out["region"] = self.region.value
        out["contact_class"] = self.contact_class
        out["stopped_during"] = self.stopped_during
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in out.items()}


@dataclasses.dataclass(frozen=True)
class ContactVerdict:
    event: ContactEvent
    violation: bool
    reasons: tuple[str, ...]  # why it is a violation ("robot_speed", "robot_peak", "hold_peak")
    worker_caused: bool
    skull: bool  # a robot-caused skull or forehead contact
    # A region pinned against the cell: how long it stayed in contact after the collision stop
    # (s, until the run's end if it was never let go), and whether it was still pinned then.
    pinned_after_stop: float = 0.0
    unreleased: bool = False

    def as_dict(self) -> dict:
        """The contact (`ContactEvent.as_dict`) with its verdict, for a report."""
        return {**self.event.as_dict(), "violation": self.violation, "reasons": list(self.reasons),
                "worker_caused": self.worker_caused, "skull": self.skull,
                "pinned_after_stop_s": self.pinned_after_stop, "unreleased": self.unreleased}


def _over(region: BodyRegion, force: float, pressure: float, contact: iso15066.Contact) -> bool:
    return (force > iso15066.force_limit(region, contact)
            or pressure > iso15066.pressure_limit(region, contact))


def judge_contact(event: ContactEvent, z_max: float, *, speed_tolerance: float,
                  end_time: float) -> ContactVerdict:
    """The rule of the module docstring for one contact; `end_time` closes one still lasting."""
    region = event.region
    reasons = []
    if event.robot_speed > z_max * (1.0 + speed_tolerance):
        reasons.append("robot_speed")
    robot_began = event.robot_began
    if robot_began:
        clamp = event.clamped_cell or event.duration(end_time) > TRANSIENT_DURATION
        contact = iso15066.Contact.QUASI_STATIC if clamp else iso15066.Contact.TRANSIENT
        if _over(region, event.peak_force, event.peak_pressure, contact):
            reasons.append("robot_peak")
    if event.held and _over(region, *event.robot_hold_force, iso15066.Contact.QUASI_STATIC):
        reasons.append("hold_peak")
    violation = bool(reasons)
    robot_caused = robot_began or violation
    pinned = event.pinned_after_stop(end_time)
    return ContactVerdict(event=event, violation=violation, reasons=tuple(reasons),
                          worker_caused=not robot_caused,
                          skull=robot_caused and region is BodyRegion.SKULL_FOREHEAD,
                          pinned_after_stop=pinned,
                          unreleased=pinned > 0 and not math.isfinite(event.end_time))


def contact_table(verdicts: list[ContactVerdict]) -> dict:
    """Counts per class and the peaks for a report: contacts, pfl_violations, worker_caused,
    skull_contacts, by_class {class: count}, and per region the largest force and pressure with
    their Table A.2 limits (quasi-static and transient)."""
    table = {"contacts": len(verdicts),
             "pfl_violations": sum(v.violation for v in verdicts),
             "worker_caused_contacts": sum(v.worker_caused for v in verdicts),
             "skull_contacts": sum(v.skull for v in verdicts),
             "pinned_after_stop_s": max((v.pinned_after_stop for v in verdicts), default=0.0),
             "unreleased_clamps": sum(v.unreleased for v in verdicts),
             "by_class": {name: sum(v.event.contact_class == name for v in verdicts)
                          for name in CLASSES},
             "violations_by_class": {name: sum(v.violation and v.event.contact_class == name
                                               for v in verdicts) for name in CLASSES}}
    peaks = {}
    for v in verdicts:
        region = v.event.region
        entry = peaks.setdefault(region.value, {
            "peak_force_n": 0.0, "peak_pressure_n_cm2": 0.0,
            "force_qs_n": iso15066.force_limit(region, iso15066.Contact.QUASI_STATIC),
            "force_transient_n": iso15066.force_limit(region, iso15066.Contact.TRANSIENT),
            "pressure_qs_n_cm2": iso15066.pressure_limit(region, iso15066.Contact.QUASI_STATIC),
            "pressure_transient_n_cm2": iso15066.pressure_limit(region,
                                                                iso15066.Contact.TRANSIENT)})
        entry["peak_force_n"] = max(entry["peak_force_n"], v.event.peak_force)
        entry["peak_pressure_n_cm2"] = max(entry["peak_pressure_n_cm2"], v.event.peak_pressure)
    table["peaks"] = peaks
    return table


def format_contact_table(rows: list[tuple[str, dict]], reaction: str) -> str:
    """The contact report: one line per approach (its `contact_table` over its runs), the contacts
    by class, the robot-caused PFL violations, the worker-caused contacts, and the largest peak
    force and pressure with the region's Table A.2 limits (quasi-static / transient)."""
    lines = [f"Contacts by class, robot reaction after the collision stop: {reaction}", ""]
    header = (f"{'Method':<42}{'contacts':>9}" + "".join(f"{name:>20}" for name in CLASSES)
              + f"{'PFL viol.':>10}{'worker':>8}{'skull':>7}{'pinned [s]':>12}"
              + "   peak F / p (region; QS/T limits)")
    lines += [header, "-" * len(header)]
    for title, table in rows:
        cells = "".join(f"{table['by_class'][name]:>14} ({table['violations_by_class'][name]})"
                        .rjust(20) for name in CLASSES)
        peaks = table["peaks"]
        worst = ""
        if peaks:
            region, p = max(peaks.items(), key=lambda kv: kv[1]["peak_force_n"] / kv[1]["force_qs_n"])
            worst = (f"{p['peak_force_n']:.0f} N / {p['peak_pressure_n_cm2']:.0f} N/cm² ({region}; "
                     f"{p['force_qs_n']:.0f}/{p['force_transient_n']:.0f} N, "
                     f"{p['pressure_qs_n_cm2']:.0f}/{p['pressure_transient_n_cm2']:.0f} N/cm²)")
        pinned = table["pinned_after_stop_s"]
        pinned = (f"{'>=' if table['unreleased_clamps'] else ''}{pinned:.2f}" if pinned > 0
                  else "-")
        lines.append(f"{title:<42}{table['contacts']:>9}{cells}{table['pfl_violations']:>10}"
                     f"{table['worker_caused_contacts']:>8}{table['skull_contacts']:>7}"
                     f"{pinned:>12}   {worst}")
    lines += ["", "per class: contacts (of them PFL violations); pinned: the longest a region "
              "stayed pinned against the cell after the collision stop (>=: still pinned when the "
              "run ended); hrsf_drake/contact_classes.py has the classes and the rule."]
    return "\n".join(lines)
