"""ContactMonitor: the contact force and pressure on each ISO/TS 15066 body region, and their peaks."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import EventStatus, LeafSystem, ValueProducer

from hrsf_drake.body_regions import BodyRegion

REGIONS: tuple[BodyRegion, ...] = tuple(BodyRegion)
PA_PER_N_PER_CM2 = 1.0e4


@dataclasses.dataclass
class RegionContacts:
    """The contacts of one ContactResults, per body region (indexed as `REGIONS`)."""

    force: np.ndarray  # N, the largest normal force on one geometry of the region
    pressure: np.ndarray  # N/cm^2, the largest hydroelastic pressure; 0 without hydroelastic contact
    hydroelastic: np.ndarray  # bool, the region has a hydroelastic contact
    point: np.ndarray  # bool, the region has a point contact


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
        r = index[geometry_regions[human]]
        hydro[r] = True
        pressure[r] = max(pressure[r], _max_pressure(surface) / PA_PER_N_PER_CM2)
    force = np.zeros(len(REGIONS))
    for geometry, value in per_geometry.items():
        r = index[geometry_regions[geometry]]
        force[r] = max(force[r], value)
    return RegionContacts(force=force, pressure=pressure, hydroelastic=hydro, point=point)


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
                 partners: Iterable[GeometryId] | None = None):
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
                RegionContacts(np.zeros(n), np.zeros(n), np.zeros(n, bool), np.zeros(n, bool))),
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
