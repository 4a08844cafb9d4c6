"""Compliant body regions: contact properties whose effective spring constant is ISO/TS 15066's k.

ISO/TS 15066 Annex A models a contact as a linear spring of the body region's effective spring
constant k (Table A.3) between the robot and the human, and its energy model (E = F^2 / 2k =
mu v^2 / 2) assumes that spring to be lossless. This module turns that model into Drake proximity
properties, so that a region pressed by the robot pushes back with F = k x:

- **Hydroelastic** (the default, where contact area and pressure matter): Drake's compliant
  hydroelastic pressure field of a primitive is p(x) = E e(x), the extent e growing linearly from 0
  on the surface to 1 at a depth h that depends on the shape (`pressure_field_depth`: the semi-axis
  of an ellipsoid along the contact axis, the radius of a capsule or sphere, the smallest half size
  of a box, min(R, L/2) of a cylinder; drake geometry/proximity/make_*_field.h). A rigid flat
  indenter of area A pressed x deep then feels F = E A x / h, a linear spring of k_eff = E A / h.
  So E = k h / A, with A the area for which Table A.3 is calibrated
  (`iso15066.REFERENCE_CONTACT_AREA`, 1 cm^2; DRAKE_NOTES "Hydroelastic with a flat indenter").
  The robot side is rigid hydroelastic (`robot_proximity_properties`).
- **Point contact** (the fallback for pairs without a hydroelastic representation): the two
  geometries' `point_stiffness` values combine in series, k = k_H k_R / (k_H + k_R). The robot side
  gets `ROBOT_POINT_STIFFNESS`, and the human side is solved for, k_H = k k_R / (k_R - k), so that
  the pair's stiffness is exactly k.
- **Dissipation**: none. The energy model is lossless, and any dissipation raises the peak force
  of a stiff-spring impact (DRAKE_NOTES). SAP (`DiscreteContactApproximation.kSap`, which the
  implicit PD actuators of the physical mannequin need anyway) models dissipation with a relaxation
  time that defaults to 0.1 s and gave peak forces several times too high: both sides set
  `("material", "relaxation_time")` to 0. The Hunt-Crossley dissipation (used by TAMSI, lagged and
  similar) is 0 as well.

The calibration is checked by `tests/test_body_compliance.py`: each region's part, pressed
quasi-statically by a 1 cm^2 flat probe, gives F/x = k within 5 %.

This module may use Drake but builds no Diagrams.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    GeometryId,
    ProximityProperties,
    Role,
    RoleAssign,
    Sphere,
)
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import ModelInstanceIndex

from hrsf_drake import iso15066
from hrsf_drake.body_regions import BodyRegion, region_of_geometry
from hrsf_drake.scene_geometry import instance_geometries

# Point stiffness of the robot's geometries (N/m): with the human side solved for, the pair is k;
# against an unsolved partner (the cell) it is effectively rigid.
ROBOT_POINT_STIFFNESS = 1.0e9
# Skin on metal or plastic; friction hardly matters for the normal contacts studied here.
HUMAN_FRICTION = CoulombFriction(static_friction=0.0, dynamic_friction=0.0)
# A hand resting on a cell surface (`physical_mannequin`'s hand_supports) grips it: dry skin on
# steel and plastics gives about 0.3-0.6 (Derler and Gerhardt, "Tribology of skin", Tribology
# Letters 45, 2012); without friction a clamped hand squeezes out sideways from under the tool.
HAND_SUPPORT_FRICTION = CoulombFriction(static_friction=0.5, dynamic_friction=0.5)
ROBOT_FRICTION = CoulombFriction(static_friction=0.5, dynamic_friction=0.5)
# The energy model is lossless (module docstring).
HUNT_CROSSLEY_DISSIPATION = 0.0
SAP_RELAXATION_TIME = 0.0

# Tessellation of the compliant (meshed) shapes, m. Under a 1 cm^2 probe 5 mm gives k within 0.5 %
# and the peak pressure within 2 % of a 2-3 mm mesh (the face, the most curved part, is the worst);
# 8 mm is 10 % off for the face. Finer meshes cost build time (up to 0.6 s for the skull at 5 mm).
COMPLIANT_RESOLUTION_HINT = 0.005
# Rigid robot shapes: a fraction of their smallest radius, within bounds (m).
_RIGID_HINT_FRACTION = 0.25
_RIGID_HINT_RANGE = (0.001, 0.01)


def _k_si(region: BodyRegion) -> float:
    return iso15066.TABLE_A3[region].spring_constant * 1000.0  # N/mm -> N/m


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(3)
    n = np.linalg.norm(v)
    if not n > 0:
        raise ValueError(f"contact axis must be a non-zero 3-vector, got {v}")
    return v / n


def contact_axis(shape) -> np.ndarray:
    """The default contact direction of `shape`, a unit vector in the shape's frame G: the outward
    normal at the shape's thinnest point (the smallest box size or ellipsoid semi-axis, first on a
    tie; radial, +Gx, for capsules, cylinders and spheres), where a region is most easily pressed.
    """
    if isinstance(shape, Box):
        sizes = [shape.width(), shape.depth(), shape.height()]
    elif isinstance(shape, Ellipsoid):
        sizes = [shape.a(), shape.b(), shape.c()]
    elif isinstance(shape, (Capsule, Cylinder, Sphere)):
        sizes = [0.0, 1.0, 1.0]
    else:
        raise TypeError(f"no contact axis for shape {type(shape).__name__}")
    axis = np.zeros(3)
    axis[int(np.argmin(sizes))] = 1.0
    return axis


def surface_distance(shape, axis_G) -> float:
    """The distance (m) from the centre of `shape` to its surface along the unit vector `axis_G`
    (G frame). For a capsule or cylinder `axis_G` must be radial (perpendicular to Gz)."""
    u = _unit(axis_G)
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2.0
        with np.errstate(divide="ignore"):
            return float(np.min(np.where(np.abs(u) > 0, half / np.abs(u), np.inf)))
    if isinstance(shape, Ellipsoid):
        s = np.array([shape.a(), shape.b(), shape.c()])
        return float(1.0 / np.linalg.norm(u / s))
    if isinstance(shape, Sphere):
        return shape.radius()
    if isinstance(shape, (Capsule, Cylinder)):
        if abs(u[2]) > 1e-9:
            raise ValueError(f"{type(shape).__name__} contact axis must be radial (no z), got {u}")
        return shape.radius()
    raise TypeError(f"no surface distance for shape {type(shape).__name__}")


def pressure_field_depth(shape, axis_G=None) -> float:
    """The depth h (m) over which Drake's compliant pressure field of `shape` grows from 0 at the
    surface to E, under the surface point that the unit vector `axis_G` (G frame, default
    `contact_axis(shape)`) points at: F = E A x / h for a flat indenter of area A pressed x deep.

    Box: the smallest half size (e = d / H for any face). Ellipsoid: the distance from the centre to
    the surface along the axis (e = 1 - |S^-1 x|; exact on a principal axis). Sphere and capsule
    (radial): the radius. Cylinder (radial): min(R, L/2).
    """
    axis_G = contact_axis(shape) if axis_G is None else _unit(axis_G)
    if isinstance(shape, Box):
        return min(shape.width(), shape.depth(), shape.height()) / 2.0
    if isinstance(shape, Cylinder):
        surface_distance(shape, axis_G)  # checks that the axis is radial
        return min(shape.radius(), shape.length() / 2.0)
    return surface_distance(shape, axis_G)


def _clamp(x: float, lo_hi: tuple[float, float]) -> float:
    return min(max(x, lo_hi[0]), lo_hi[1])


@dataclasses.dataclass(frozen=True)
class RegionCompliance:
    """The contact parameters of one body-region geometry (SI units)."""

    region: BodyRegion
    spring_constant: float  # k of Table A.3, N/m
    contact_area: float  # A for which k_eff = k, m^2
    field_depth: float  # h, m
    hydroelastic_modulus: float  # E = k h / A, Pa
    point_stiffness: float  # human side of a point contact, N/m (series with the robot: k)
    resolution_hint: float  # m

    def effective_stiffness(self, contact_area: float) -> float:
        """k_eff = E A / h (N/m) of a hydroelastic contact with a flat indenter of area A (m^2)."""
        return self.hydroelastic_modulus * contact_area / self.field_depth


def region_compliance(region: BodyRegion, shape, *, axis_G=None,
                      contact_area_cm2: float = iso15066.REFERENCE_CONTACT_AREA,
                      resolution_hint: float = COMPLIANT_RESOLUTION_HINT) -> RegionCompliance:
    """The contact parameters that make `shape` (a part of `region`) a spring of Table A.3's k.

    Args:
        region: the body region whose k is used.
        shape: the part's Drake shape (Box, Ellipsoid, Sphere, Capsule or Cylinder).
        axis_G: the direction (in the shape's frame) in which the part is pressed; default
            `contact_axis(shape)`.
        contact_area_cm2: the indenter area A for which the hydroelastic k_eff equals k.
        resolution_hint: the tessellation of meshed shapes (m).
    """
    if not (math.isfinite(contact_area_cm2) and contact_area_cm2 > 0):
        raise ValueError(f"contact_area_cm2 must be > 0, got {contact_area_cm2}")
    k = _k_si(region)
    area = contact_area_cm2 * 1e-4
    depth = pressure_field_depth(shape, axis_G)
    k_robot = ROBOT_POINT_STIFFNESS
    return RegionCompliance(
        region=region, spring_constant=k, contact_area=area, field_depth=depth,
        hydroelastic_modulus=k * depth / area,
        point_stiffness=k * k_robot / (k_robot - k),
        resolution_hint=resolution_hint)


def _add_common(properties: ProximityProperties, *, point_stiffness: float,
                friction: CoulombFriction) -> ProximityProperties:
    AddContactMaterial(dissipation=HUNT_CROSSLEY_DISSIPATION, point_stiffness=point_stiffness,
                       friction=friction, properties=properties)
    properties.AddProperty("material", "relaxation_time", SAP_RELAXATION_TIME)
    return properties


def human_proximity_properties(compliance: RegionCompliance, *,
                               friction: CoulombFriction = HUMAN_FRICTION) -> ProximityProperties:
    """Compliant hydroelastic properties (E, mesh resolution) plus the point-contact fallback
    stiffness, no dissipation and SAP relaxation time 0 (module docstring)."""
    properties = ProximityProperties()
    AddCompliantHydroelasticProperties(compliance.resolution_hint,
                                       compliance.hydroelastic_modulus, properties)
    return _add_common(properties, point_stiffness=compliance.point_stiffness,
                       friction=friction)


def _smallest_radius(shape) -> float:
    if isinstance(shape, Box):
        return min(shape.width(), shape.depth(), shape.height()) / 2.0
    if isinstance(shape, Ellipsoid):
        return min(shape.a(), shape.b(), shape.c())
    if isinstance(shape, (Sphere, Capsule, Cylinder)):
        return shape.radius()
    raise TypeError(f"no rigid hydroelastic representation for shape {type(shape).__name__}")


def robot_proximity_properties(shape) -> ProximityProperties:
    """Rigid hydroelastic properties for a robot or tool geometry (so that a compliant region
    meets it with a pressure field), `ROBOT_POINT_STIFFNESS` for point contact, no dissipation."""
    properties = ProximityProperties()
    AddRigidHydroelasticProperties(
        _clamp(_RIGID_HINT_FRACTION * _smallest_radius(shape), _RIGID_HINT_RANGE), properties)
    return _add_common(properties, point_stiffness=ROBOT_POINT_STIFFNESS, friction=ROBOT_FRICTION)


def set_region_compliance(plant, scene_graph, instance: ModelInstanceIndex, *,
                          contact_area_cm2: float = iso15066.REFERENCE_CONTACT_AREA,
                          resolution_hint: float = COMPLIANT_RESOLUTION_HINT
                          ) -> dict[GeometryId, RegionCompliance]:
    """Replaces the proximity properties of every collision geometry of `instance` (a mannequin)
    by its body region's compliant properties, and returns them by geometry.

    Each geometry's region comes from its name (`body_regions.region_of_geometry`), its depth from
    its shape along `contact_axis`; `resolution_hint` trades the meshes' fidelity for build time
    (5 mm: about 3 s for the whole mannequin). Call before `plant.Finalize()`.
    """
    if plant.is_finalized():
        raise RuntimeError("set_region_compliance() must be called before plant.Finalize()")
    inspector = scene_graph.model_inspector()
    result = {}
    for geometry_id in instance_geometries(plant, inspector, instance, Role.kProximity):
        name = inspector.GetName(geometry_id)
        region = region_of_geometry(name)
        if region is None:
            raise ValueError(f"geometry {name!r} is not a body part of body_regions.MANNEQUIN_PARTS")
        compliance = region_compliance(region, inspector.GetShape(geometry_id),
                                       contact_area_cm2=contact_area_cm2,
                                       resolution_hint=resolution_hint)
        scene_graph.AssignRole(plant.get_source_id(), geometry_id,
                               human_proximity_properties(compliance), RoleAssign.kReplace)
        result[geometry_id] = compliance
    return result


def set_robot_contact_properties(plant, scene_graph, instance: ModelInstanceIndex
                                 ) -> list[GeometryId]:
    """Replaces the proximity properties of every collision geometry of `instance` (the robot and
    its tool) by `robot_proximity_properties`. Call before `plant.Finalize()`."""
    if plant.is_finalized():
        raise RuntimeError("set_robot_contact_properties() must be called before plant.Finalize()")
    inspector = scene_graph.model_inspector()
    ids = instance_geometries(plant, inspector, instance, Role.kProximity)
    for geometry_id in ids:
        scene_graph.AssignRole(plant.get_source_id(), geometry_id,
                               robot_proximity_properties(inspector.GetShape(geometry_id)),
                               RoleAssign.kReplace)
    return ids
