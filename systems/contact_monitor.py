"""ContactMonitor: the contact force and pressure on each ISO/TS 15066 body region, and their peaks."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId, QueryObject
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import EventStatus, LeafSystem, ValueProducer

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.contact_classes import DEFAULT_CLAMP_GAP, HOLD_PUSH_SPEED, ContactEvent

REGIONS: tuple[BodyRegion, ...] = tuple(BodyRegion)
PA_PER_N_PER_CM2 = 1.0e4


@dataclasses.dataclass
class RegionContacts:
    """The contacts of one ContactResults, per body region (indexed as `REGIONS`)."""

    force: np.ndarray  # N, the largest normal force on one geometry of the region
    pressure: np.ndarray  # N/cm^2, the largest hydroelastic pressure; 0 without hydroelastic contact
    hydroelastic: np.ndarray  # bool, the region has a hydroelastic contact
    point: np.ndarray  # bool, the region has a point contact
    # Per region (None without contact): the most loaded contact's (human geometry, robot
    # geometry, contact point p_W, unit normal n_W from the robot into the person).
    contacts: list | None = None


# Faces sampled for a hydroelastic contact's normal (the compliant field's gradient direction).
_NORMAL_SAMPLES = 8


def _contact_normal(surface) -> np.ndarray | None:
    """The direction of a hydroelastic contact: the mean of the compliant body's pressure-field
    gradient (its inward surface normal) over up to `_NORMAL_SAMPLES` faces spread over the surface;
    None without a gradient. Sampling keeps this cheap; over a 1 cm^2 probe on the most curved
    regions the gradient turns by a few degrees, a cosine error below 1 %."""
    n_faces = surface.num_faces()
    if n_faces == 0:
        return None
    if surface.HasGradE_M():
        grad = surface.EvaluateGradE_M_W
    elif surface.HasGradE_N():
        grad = surface.EvaluateGradE_N_W
    else:
        return None
    faces = np.unique(np.linspace(0, n_faces - 1, min(n_faces, _NORMAL_SAMPLES)).astype(int))
    g = np.zeros(3)
    for f in faces:
        v = np.asarray(grad(int(f)))
        norm = np.linalg.norm(v)
        if norm > 0:
            g += v / norm
    norm = np.linalg.norm(g)
    return g / norm if norm > 1e-12 else None


def _max_pressure(surface) -> float:
    """The largest pressure (Pa) on a contact surface: a vertex value of its linear field."""
    field = surface.tri_e_MN() if surface.is_triangle() else surface.poly_e_MN()
    return max((field.EvaluateAtVertex(v) for v in range(surface.num_vertices())), default=0.0)


def measure_region_contacts(contact_results: ContactResults,
                            geometry_regions: Mapping[GeometryId, BodyRegion],
                            partners: frozenset[GeometryId] | None = None) -> RegionContacts:
    """Per body region, the normal contact force and the hydroelastic peak pressure now.

    A contact counts when one of its geometries is in `geometry_regions` (a human geometry) and the
    other is in `partners` (e.g. the robot's geometries), or, with `partners` None, is any geometry
    that is not human. The force on a geometry is the sum of its contacts' forces, resolved along
    each contact's normal (for a hydroelastic contact, the direction of the compliant field's
    gradient, `_contact_normal`: the sideways pressure on the flanks of a deeply pressed indenter
    does not count); a region's force is its most loaded geometry's. The pressure is the largest
    vertex value of the hydroelastic pressure field on any of the region's contact surfaces;
    point contacts give none.
    """
    index = {region: i for i, region in enumerate(REGIONS)}
    per_geometry: dict[GeometryId, float] = {}
    loads: dict[GeometryId, tuple] = {}  # human geometry -> (force, partner, p_W, n_W)
    pressure = np.zeros(len(REGIONS))
    hydro = np.zeros(len(REGIONS), dtype=bool)
    point = np.zeros(len(REGIONS), dtype=bool)

    def human_of(id_a, id_b):
        for human, other in ((id_a, id_b), (id_b, id_a)):
            if human in geometry_regions and other not in geometry_regions and (
                    partners is None or other in partners):
                return human
        return None

    for i in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(i)
        pair = info.point_pair()
        human = human_of(pair.id_A, pair.id_B)
        if human is None:
            continue
        normal_force = abs(float(np.dot(info.contact_force(), pair.nhat_BA_W)))
        per_geometry[human] = per_geometry.get(human, 0.0) + normal_force
        point[index[geometry_regions[human]]] = True
        # nhat_BA_W points from B into A: into the person when the person is A.
        n_W = np.asarray(pair.nhat_BA_W) * (1.0 if human == pair.id_A else -1.0)
        partner = pair.id_B if human == pair.id_A else pair.id_A
        _keep_largest(loads, human, normal_force, partner, np.asarray(info.contact_point()), n_W)
    for i in range(contact_results.num_hydroelastic_contacts()):
        info = contact_results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        human = human_of(surface.id_M(), surface.id_N())
        if human is None:
            continue
        f = np.asarray(info.F_Ac_W().translational())
        n = _contact_normal(surface)
        normal_force = abs(float(f @ n)) if n is not None else float(np.linalg.norm(f))
        per_geometry[human] = per_geometry.get(human, 0.0) + normal_force
        if n is not None:
            # The person's pressure-field gradient points into the person.
            partner = surface.id_N() if human == surface.id_M() else surface.id_M()
            n_W = n if _human_is_compliant(surface, human) else -n
            _keep_largest(loads, human, normal_force, partner, np.asarray(surface.centroid()), n_W)
        r = index[geometry_regions[human]]
        hydro[r] = True
        pressure[r] = max(pressure[r], _max_pressure(surface) / PA_PER_N_PER_CM2)
    force = np.zeros(len(REGIONS))
    contacts: list = [None] * len(REGIONS)
    for geometry, value in per_geometry.items():
        r = index[geometry_regions[geometry]]
        if value >= force[r]:
            force[r] = value
            if geometry in loads:
                _, partner, p_W, n_W = loads[geometry]
                contacts[r] = (geometry, partner, p_W, n_W)
    return RegionContacts(force=force, pressure=pressure, hydroelastic=hydro, point=point,
                          contacts=contacts)


def _keep_largest(loads: dict, human, force: float, partner, p_W, n_W) -> None:
    if human not in loads or force > loads[human][0]:
        loads[human] = (force, partner, p_W, n_W)


def _human_is_compliant(surface, human) -> bool:
    """Whether `_contact_normal`'s gradient is the person's field (M's when M has one)."""
    return (human == surface.id_M()) == bool(surface.HasGradE_M())


class ContactMonitor(LeafSystem):
    """
    .. pydrake_system::

        name: ContactMonitor
        input_ports:
        - contact_results
        output_ports:
        - contact_force
        - contact_pressure
        - peak_force
        - peak_force_time
        - peak_pressure
        - peak_pressure_time
        - contact_events

    With `attribution` (a `ContactAttribution`) the system has four more inputs, `body_poses`
    and `body_spatial_velocities` (the plant's), `stop` (the robot's collision stop, 1 once
    latched) and `query_object` (the SceneGraph's), and records every contact of a region with
    the robot as a `contact_classes.ContactEvent` (abstract state, updated every `period`): at its
    onset the velocities of both contact points along the contact normal (the most loaded
    contact of the region; from the robot into the person), then its peaks, whether and when the
    stop latched during it, the peaks in the robot's hold (all of it, and the samples at which the
    robot's contact point moved into the person faster than `HOLD_PUSH_SPEED`), and whether a cell
    geometry came within `clamp_gap` of the region's geometry. `contact_events` is the tuple of
    them, the last one still open (NaN `end_time`) while it lasts; without `attribution` it stays
    empty.

    Every output is a vector with one entry per ISO/TS 15066 body region, in the order of
    `BodyRegion` (`REGIONS`). `contact_force` (N) and `contact_pressure` (N/cm^2) are the values of
    the current `contact_results` (`measure_region_contacts`: the normal force on the region's most
    loaded geometry, and the largest hydroelastic pressure, 0 where the region has only point
    contacts or none). The peaks are held in discrete state: a periodic update every `period`
    seconds compares the current values with the held peaks and keeps the larger ones with the time
    of the update (peak times are NaN until the region is first touched). Sample at the plant's
    time step so that no step's peak is missed; the outputs of the peaks depend only on the state.

    Args:
        geometry_regions: the body region of each human geometry (e.g. from
            `mannequin.region_geometries`).
        period: the update period (s), normally the MultibodyPlant's time step.
        partners: the geometries (e.g. the robot's) whose contacts with the human count; None
            counts contacts with any non-human geometry.
    """

    def __init__(self, geometry_regions: Mapping[GeometryId, BodyRegion], period: float, *,
                 partners: Iterable[GeometryId] | None = None,
                 attribution: "ContactAttribution | None" = None):
        super().__init__()
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period}")
        if not geometry_regions:
            raise ValueError("geometry_regions is empty: there is no human geometry to monitor")
        self._geometry_regions = dict(geometry_regions)
        self._partners = None if partners is None else frozenset(partners)
        n = len(REGIONS)
        self._n = n
        self._contact_results_port = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._contacts_cache = self.DeclareCacheEntry(
            "region_contacts",
            ValueProducer(allocate=lambda: AbstractValue.Make(
                RegionContacts(np.zeros(n), np.zeros(n), np.zeros(n, bool), np.zeros(n, bool),
                               [None] * n)),
                calc=self._calc_region_contacts),
            prerequisites_of_calc={self._contact_results_port.ticket()})
        # State: [peak_force (n), peak_force_time (n), peak_pressure (n), peak_pressure_time (n)].
        initial = np.concatenate([np.zeros(n), np.full(n, np.nan), np.zeros(n), np.full(n, np.nan)])
        self._state_index = self.DeclareDiscreteState(initial)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update_peaks)
        state_only = {self.xd_ticket()}
        self._contact_force_port = self.DeclareVectorOutputPort(
            "contact_force", n, lambda c, out: out.SetFromVector(self._contacts(c).force),
            prerequisites_of_calc={self._contact_results_port.ticket()})
        self._contact_pressure_port = self.DeclareVectorOutputPort(
            "contact_pressure", n, lambda c, out: out.SetFromVector(self._contacts(c).pressure),
            prerequisites_of_calc={self._contact_results_port.ticket()})
        for name, block in (("peak_force", 0), ("peak_force_time", 1), ("peak_pressure", 2),
                            ("peak_pressure_time", 3)):
            self.DeclareVectorOutputPort(
                name, n, lambda c, out, b=block: out.SetFromVector(self._state_block(c, b)),
                prerequisites_of_calc=state_only)
        self._attribution = attribution
        self._events_index = self.DeclareAbstractState(AbstractValue.Make(_EventLog((), ())))
        self.DeclareAbstractOutputPort(
            "contact_events", lambda: AbstractValue.Make(()),
            lambda c, out: out.set_value(self.events(c)),
            prerequisites_of_calc={self.abstract_state_ticket(self._events_index)})
        if attribution is not None:
            self._poses = self.DeclareAbstractInputPort("body_poses",
                                                        AbstractValue.Make([RigidTransform()]))
            self._velocities = self.DeclareAbstractInputPort(
                "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()]))
            self._stop = self.DeclareVectorInputPort("stop", 1)
            self._query = self.DeclareAbstractInputPort("query_object",
                                                        AbstractValue.Make(QueryObject()))
            self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update_events)

    def _calc_region_contacts(self, context, value):
        results = self._contact_results_port.Eval(context)
        value.set_value(measure_region_contacts(results, self._geometry_regions, self._partners))

    def _contacts(self, context) -> RegionContacts:
        return self._contacts_cache.Eval(context)

    def _state_block(self, context, block: int) -> np.ndarray:
        x = context.get_discrete_state(self._state_index).get_value()
        return x[block * self._n:(block + 1) * self._n]

    def _update_peaks(self, context, discrete_state):
        n = self._n
        x = np.array(context.get_discrete_state(self._state_index).get_value())
        now = self._contacts(context)
        t = context.get_time()
        changed = False
        for value, block in ((now.force, 0), (now.pressure, 2)):
            peak = x[block * n:(block + 1) * n]
            times = x[(block + 1) * n:(block + 2) * n]
            higher = value > peak
            if np.any(higher):
                changed = True
                peak[higher] = value[higher]
                times[higher] = t
        if not changed:
            return EventStatus.DidNothing()
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
        return EventStatus.Succeeded()

    def region_index(self, region: BodyRegion) -> int:
        return REGIONS.index(region)

    def events(self, context) -> tuple[ContactEvent, ...]:
        """Every contact recorded so far (the open ones with a NaN end_time)."""
        return context.get_abstract_state(self._events_index).get_value().events

    def _point_speeds(self, context, human, robot, p_W, n_W) -> tuple[float, float]:
        """(the robot's contact point's speed along n_W, the person's against it), m/s."""
        poses = self._poses.Eval(context)
        velocities = self._velocities.Eval(context)

        def velocity(geometry):
            body = self._attribution.bodies[geometry]
            V = velocities[body]
            r = p_W - poses[body].translation()
            return np.asarray(V.translational()) + np.cross(V.rotational(), r)

        return float(velocity(robot) @ n_W), float(-velocity(human) @ n_W)

    def _near_cell(self, context, human) -> bool:
        query = self._query.Eval(context)
        gap = self._attribution.clamp_gap
        return any(query.ComputeSignedDistancePairClosestPoints(human, cell).distance <= gap
                   for cell in self._attribution.cell_geometries)

    def _update_events(self, context, state):
        log = context.get_abstract_state(self._events_index).get_value()
        now = self._contacts(context)
        t = context.get_time()
        stopped = bool(self._stop.Eval(context)[0] > 0.5)
        events = list(log.events)
        open_ = dict(log.open)
        changed = False
        for r, region in enumerate(REGIONS):
            force, pressure = float(now.force[r]), float(now.pressure[r])
            k = open_.get(r)
            if force <= 0.0:
                if k is not None:
                    events[k] = dataclasses.replace(events[k], end_time=t)
                    del open_[r]
                    changed = True
                continue
            contact = now.contacts[r]  # None for a contact without a normal
            if k is None:
                if contact is None:
                    continue  # no attribution without a normal
                human, robot, p_W, n_W = contact
                robot_speed, worker_speed = self._point_speeds(context, human, robot, p_W, n_W)
                events.append(ContactEvent(region=region, onset_time=t, robot_speed=robot_speed,
                                           worker_speed=worker_speed, stopped_at_onset=stopped))
                k = open_[r] = len(events) - 1
            event = events[k]
            updates = {}
            if force > event.peak_force:
                updates.update(peak_force=force, peak_force_time=t)
            if pressure > event.peak_pressure:
                updates["peak_pressure"] = pressure
            if stopped and not event.stopped_at_onset and not event.stopped_during:
                updates["stop_time"] = t
            if stopped and t >= event.onset_time + self._attribution.impact_durations[r]:
                if force > event.hold_peak_force:
                    updates["hold_peak_force"] = force
                if pressure > event.hold_peak_pressure:
                    updates["hold_peak_pressure"] = pressure
                if contact is not None and (force > event.hold_push_peak_force
                                            or pressure > event.hold_push_peak_pressure):
                    robot_speed, _ = self._point_speeds(context, *contact)
                    if robot_speed > HOLD_PUSH_SPEED:
                        if force > event.hold_push_peak_force:
                            updates["hold_push_peak_force"] = force
                        if pressure > event.hold_push_peak_pressure:
                            updates["hold_push_peak_pressure"] = pressure
            if (not event.clamped_cell and contact is not None
                    and self._near_cell(context, contact[0])):
                updates["clamped_cell"] = True
            if updates:
                events[k] = dataclasses.replace(event, **updates)
                changed = True
        if not changed:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._events_index).set_value(
            _EventLog(tuple(events), tuple(open_.items())))
        return EventStatus.Succeeded()


@dataclasses.dataclass(frozen=True)
class _EventLog:
    events: tuple  # ContactEvent, in onset order
    open: tuple  # (region index, index into events) of the contacts that last


@dataclasses.dataclass(frozen=True)
class ContactAttribution:
    """What the ContactMonitor needs to attribute contacts: the body (its BodyIndex as an int) of
    every human and robot geometry, the cell's geometries and the clamp gap (m)."""

    bodies: Mapping[GeometryId, int]
    cell_geometries: tuple[GeometryId, ...] = ()
    clamp_gap: float = DEFAULT_CLAMP_GAP
    # Per region (REGIONS order), the free impact's duration (s, `iso15066.impact_duration`):
    # after it, a contact that lasts while the robot is stopped is the robot's hold.
    impact_durations: tuple[float, ...] = (0.0,) * len(REGIONS)
