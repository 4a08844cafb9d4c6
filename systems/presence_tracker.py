"""PresenceTracker: the perception's frames as the safety logic may take them (core: presence)."""

from __future__ import annotations

import dataclasses

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hrsf_drake.perception.types import PerceptionOutput
from hrsf_drake.presence import (
    MonitoredArea, PresenceStep, Track, check_exit_margin, track_presence)

# The `track` output's entries.
TRACK_NAMES = ("tracked", "lost", "last_edge_distance", "last_seen_time", "filled_regions")


def _frame_key(output: PerceptionOutput | None):
    return None if output is None else (output.method, output.capture_time, output.release_time)


@dataclasses.dataclass(frozen=True)
class _TrackerState:
    consumed: tuple | None = None  # the key of the last frame folded into the track
    step: PresenceStep = PresenceStep(Track(), None)  # that frame's result

    def __deepcopy__(self, memo):
        return self  # immutable


class PresenceTracker(LeafSystem):
    """Keeps a track of the person between perception frames and completes each frame.

    .. pydrake_system::

        name: PresenceTracker
        input_ports:
        - body_points
        output_ports:
        - body_points
        - track

    - ``body_points`` (input, abstract): the perception's latest `PerceptionOutput` (or None).
    - ``body_points`` (output, abstract): the frame the SeparationMonitor and VelocityLimiter see
      (`hrsf_drake.presence.track_presence`): per-region frames with the regions not seen assumed
      at the closest seen point; NO_PERSON turned into PERSON_LOST while a person tracked inside
      the monitored area is out of sight. Capture and release times are the input's, so the
      limiter's staleness check is unchanged.
    - ``track`` (5): `TRACK_NAMES`: tracked (0/1), lost (0/1), how far inside the monitored area's
      edge the person was last seen (m, NaN if untracked), when (s, capture time, NaN if untracked),
      and how many regions the current frame assumed.

    Timing. The track (abstract state) is advanced once per new frame, by a periodic unrestricted
    update every `period` s, which must be shorter than the perception's frame period so that no
    frame is skipped. The outputs never wait for it: a frame not yet folded into the track is
    tracked on the fly from the stored track (`track_presence` is a pure function), so the tracker
    adds no latency. If evaluating the input raises, the outputs raise too (the VelocityLimiter
    fails safe on that) and the track stays as it was.
    """

    def __init__(self, area: MonitoredArea, *, exit_margin: float, period: float):
        super().__init__()
        if not period > 0:
            raise ValueError(f"period must be > 0 s, got {period}")
        if not callable(getattr(area, "distance_to_edge", None)):
            raise TypeError(f"area must have distance_to_edge(xy), got {type(area).__name__}")
        self._area = area
        self._exit_margin = check_exit_margin(exit_margin)
        self._points_port = self.DeclareAbstractInputPort("body_points", AbstractValue.Make(None))
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(_TrackerState()))
        self._step = self.DeclareCacheEntry(
            "step", ValueProducer(allocate=lambda: AbstractValue.Make(PresenceStep(Track(), None)),
                                  calc=lambda context, value: value.set_value(
                                      self._compute_step(context))),
            {self._points_port.ticket(), self.abstract_state_ticket(self._state_index)})
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._on_update)
        tickets = {self._step.ticket()}
        self.DeclareAbstractOutputPort("body_points", lambda: AbstractValue.Make(None),
                                       self._calc_points, prerequisites_of_calc=tickets)
        self.DeclareVectorOutputPort("track", len(TRACK_NAMES), self._calc_track,
                                     prerequisites_of_calc=tickets)

    @property
    def exit_margin(self) -> float:
        return self._exit_margin

    @property
    def area(self) -> MonitoredArea:
        return self._area

    def step(self, context) -> PresenceStep:
        """The current frame through the tracker (track, completed frame, regions assumed)."""
        return self._step.Eval(context)

    def _state(self, context) -> _TrackerState:
        return context.get_abstract_state(self._state_index).get_value()

    def _compute_step(self, context) -> PresenceStep:
        state = self._state(context)
        output = self._points_port.Eval(context)
        if _frame_key(output) == state.consumed:
            return state.step
        return track_presence(state.step.track, output, self._area,
                              exit_margin=self._exit_margin)

    def _on_update(self, context, state):
        current = self._state(context)
        try:
            output = self._points_port.Eval(context)
        except Exception:  # noqa: BLE001 - the outputs raise too, and the limiter fails safe
            return  # the track stays as it was
        key = _frame_key(output)
        if key != current.consumed:
            state.get_mutable_abstract_state(self._state_index).set_value(
                _TrackerState(key, self.step(context)))

    def _calc_points(self, context, output):
        output.set_value(self.step(context).output)

    def _calc_track(self, context, output: BasicVector):
        step = self.step(context)
        track = step.track
        output.SetFromVector([float(track.tracked), float(track.lost), track.last_edge_distance,
                              track.last_seen_time, float(len(step.filled))])
