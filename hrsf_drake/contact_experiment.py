"""The plant side of the contact experiments: body-region specimens and the robot's contact probe.

The paper measured contact forces with a force gauge against which the robot's tool moved, for two
situations (its figure "force_determination"):

- **transient** (`iso15066.Contact.TRANSIENT`): the tool moves towards the operator and hits a body
  region that is free to recoil. The specimen is the region's part of the mannequin with its
  Table A.3 effective mass m_H, on a frictionless prismatic joint along the tool's motion.
- **quasi-static** (`iso15066.Contact.QUASI_STATIC`): a vertical move clamps the region against
  the table. The specimen lies on the table top, backed rigidly (held in place, not in contact
  with the table: the table's own compliance and the tissue behind the part are in Table A.3's k
  already, and a second compliant contact underneath would be in series with it).

Both kinds hang from two locked lateral prismatic joints, so that repeated runs can hit the
region a little off its nominal point (`set_specimen_offset`) without rebuilding the plant.

A specimen is one part of the mannequin (`REPRESENTATIVE_PARTS`, its shape read from the mannequin
model), with the compliant contact properties of `body_compliance`, oriented so that its contact
axis (`body_compliance.contact_axis`) faces the oncoming tool. The tool meets it with a flat square
probe of the area for which Table A.3's k holds (1 cm^2 by default; Table A.2's pressures were
measured with a 1.4 x 1.4 cm probe) on the screwdriver's tip, in place of the bit's own collision
geometry.

This module may use Drake but builds no Diagrams.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from pydrake.geometry import (
    Box,
    CollisionFilterDeclaration,
    GeometryId,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    ModelInstanceIndex,
    PrismaticJoint,
    SpatialInertia,
    UnitInertia,
)

from hrsf_drake import body_compliance, cell_model, iso15066, model_paths
from hrsf_drake.body_regions import BodyRegion, MANNEQUIN_PARTS
from hrsf_drake.iso15066 import Contact
from hrsf_drake.scene_geometry import instance_geometries

R = BodyRegion

# The mannequin part that stands for each region in the experiments (the left side of paired parts).
REPRESENTATIVE_PARTS: dict[BodyRegion, str] = {
    R.SKULL_FOREHEAD: "skull",
    R.FACE: "face",
    R.NECK: "neck",
    R.BACK_SHOULDERS: "upper_back",
    R.CHEST: "chest",
    R.ABDOMEN: "abdomen",
    R.PELVIS: "pelvis",
    R.UPPER_ARMS: "upper_arm_left",
    R.LOWER_ARMS: "lower_arm_left",
    R.HANDS: "hand_left",
    R.THIGHS: "thigh_left",
    R.LOWER_LEGS: "lower_leg_left",
}
assert all(MANNEQUIN_PARTS[p] is r for r, p in REPRESENTATIVE_PARTS.items())

TOOL_BODY = "tool"
TOOL_TIP_GEOMETRY = "tool_bit"
PROBE_LENGTH = 0.02  # m, along the tool axis, ending at the TCP
SPECIMEN_RGBA = (0.93, 0.75, 0.62, 1.0)
PROBE_RGBA = (0.2, 0.2, 0.8, 1.0)


@functools.cache
def _mannequin_shapes() -> dict[str, object]:
    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    parser = Parser(plant, scene_graph)
    model_paths.configure_parser(parser)
    (instance,) = parser.AddModels(url=model_paths.MANNEQUIN_URL)
    inspector = scene_graph.model_inspector()
    shapes = {}
    for geometry_id in instance_geometries(plant, inspector, instance, Role.kProximity):
        shapes[inspector.GetName(geometry_id).rsplit("::", 1)[-1]] = (
            inspector.GetShape(geometry_id).Clone())
    return shapes


def part_shape(part: str):
    """The collision shape of a mannequin part (a copy), as the mannequin model defines it."""
    shapes = _mannequin_shapes()
    if part not in shapes:
        raise ValueError(f"the mannequin has no part {part!r}; it has {sorted(shapes)}")
    return shapes[part].Clone()


def table_top_height() -> float:
    """The height (m) of the cell's table top face, from the cell model."""
    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    cell_model.add_robot_and_cell(plant)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    for geometry_id in inspector.GetAllGeometryIds(Role.kProximity):
        if inspector.GetName(geometry_id).rsplit("::", 1)[-1] == "table_top":
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id))
            X_WG = (plant.EvalBodyPoseInWorld(context, body)
                    @ inspector.GetPoseInFrame(geometry_id))
            return float(X_WG.translation()[2] + inspector.GetShape(geometry_id).height() / 2)
    raise ValueError("the cell model has no geometry named 'table_top'")


@dataclasses.dataclass(frozen=True)
class Specimen:
    """A body-region specimen in a plant."""

    region: BodyRegion
    contact: Contact
    part: str
    body_name: str
    geometry_id: GeometryId
    compliance: body_compliance.RegionCompliance
    mass: float  # kg, m_H of Table A.3
    # Contact point (where the tool's line meets the specimen's surface) and the tool's motion.
    p_WC: np.ndarray
    u_W: np.ndarray
    # The two prismatic joints that shift the specimen sideways (perpendicular to u_W, along the
    # columns of `lateral_axes_W`), locked at the offset of a run, and the recoil joint along u_W
    # of a transient specimen (None: the specimen is welded to its lateral mount).
    lateral_joint_names: tuple[str, str]
    lateral_axes_W: np.ndarray  # 3 x 2
    recoil_joint_name: str | None


def specimen_pose(region: BodyRegion, p_WC, u_W) -> RigidTransform:
    """X_WG of a region's specimen whose contact axis points against `u_W` (towards the oncoming
    tool) with its surface point on that axis at `p_WC`."""
    shape = part_shape(REPRESENTATIVE_PARTS[region])
    axis_G = body_compliance.contact_axis(shape)
    u = np.asarray(u_W, dtype=float)
    u = u / np.linalg.norm(u)
    R_WG = RotationMatrix.MakeFromOneVector(-u, int(np.argmax(np.abs(axis_G))))
    d = body_compliance.surface_distance(shape, axis_G)
    return RigidTransform(R_WG, np.asarray(p_WC, dtype=float) + d * u)


def specimen_thickness(region: BodyRegion) -> float:
    """The extent (m) of a region's specimen along its contact axis."""
    shape = part_shape(REPRESENTATIVE_PARTS[region])
    return 2.0 * body_compliance.surface_distance(shape, body_compliance.contact_axis(shape))


def lateral_basis(u_W) -> np.ndarray:
    """Two unit vectors (columns, 3 x 2) perpendicular to `u_W`."""
    return RotationMatrix.MakeFromOneVector(np.asarray(u_W, dtype=float), 2).matrix()[:, :2]


_MOUNT_MASS = 1e-3  # kg, the bodies between the lateral joints


def add_specimen(plant: MultibodyPlant, region: BodyRegion, contact: Contact, *, p_WC, u_W,
                 contact_area_cm2: float = iso15066.REFERENCE_CONTACT_AREA,
                 model_name: str = "specimen") -> Specimen:
    """Adds the specimen of `region` for `contact` to `plant` (not finalized, registered with a
    SceneGraph): its surface at `p_WC`, facing the tool that moves along `u_W`.

    The specimen hangs from two lateral prismatic joints (perpendicular to `u_W`), so that a run
    can shift it sideways (`set_specimen_offset`, which locks them). Transient: below those, a
    frictionless prismatic joint along `u_W` carries a body of Table A.3's effective mass m_H, at
    rest at 0. Quasi-static: the specimen is welded to the lateral mount (rigidly backed). The
    specimen has no gravity (the rest of the body carries its weight; the ISO model has none).
    """
    if plant.is_finalized():
        raise RuntimeError("add_specimen() must be called before plant.Finalize()")
    part = REPRESENTATIVE_PARTS[region]
    shape = part_shape(part)
    compliance = body_compliance.region_compliance(region, shape,
                                                   contact_area_cm2=contact_area_cm2)
    u = np.asarray(u_W, dtype=float)
    u = u / np.linalg.norm(u)
    X_WG = specimen_pose(region, p_WC, u)
    R_GW = X_WG.rotation().inverse()
    axes_W = lateral_basis(u)
    instance = plant.AddModelInstance(model_name)
    mass = iso15066.TABLE_A3[region].effective_mass
    body = plant.AddRigidBody(
        f"{model_name}_{part}", instance,
        SpatialInertia(mass, np.zeros(3), UnitInertia.SolidSphere(0.05)))
    geometry_id = plant.RegisterCollisionGeometry(
        body, RigidTransform(), shape, part, body_compliance.human_proximity_properties(compliance))
    plant.RegisterVisualGeometry(body, RigidTransform(), shape, part, np.array(SPECIMEN_RGBA))
    parent = plant.AddFrame(FixedOffsetFrame(f"{model_name}_mount", plant.world_frame(), X_WG))
    lateral_names = []
    for i in range(2):
        name = f"{model_name}_lateral_{i + 1}"
        link = plant.AddRigidBody(f"{model_name}_mount_{i + 1}", instance, SpatialInertia(
            _MOUNT_MASS, np.zeros(3), UnitInertia.SolidSphere(0.01)))
        plant.AddJoint(PrismaticJoint(name, parent, link.body_frame(), R_GW @ axes_W[:, i]))
        lateral_names.append(name)
        parent = link.body_frame()
    recoil_name = None
    if contact is Contact.TRANSIENT:
        recoil_name = f"{model_name}_recoil"
        plant.AddJoint(PrismaticJoint(recoil_name, parent, body.body_frame(), R_GW @ u))
    else:
        plant.WeldFrames(parent, body.body_frame(), RigidTransform())
    plant.set_gravity_enabled(instance, False)
    return Specimen(region=region, contact=contact, part=part, body_name=body.name(),
                    geometry_id=geometry_id, compliance=compliance, mass=mass,
                    p_WC=np.asarray(p_WC, dtype=float), u_W=u,
                    lateral_joint_names=tuple(lateral_names), lateral_axes_W=axes_W,
                    recoil_joint_name=recoil_name)


def set_specimen_offset(plant: MultibodyPlant, plant_context, specimen: Specimen,
                        offset) -> None:
    """Shifts the specimen sideways by `offset` (2 numbers, m, along `specimen.lateral_axes_W`)
    and locks it there; a transient specimen's recoil joint is at rest at 0, free."""
    offset = np.asarray(offset, dtype=float).reshape(2)
    for name, value in zip(specimen.lateral_joint_names, offset):
        joint = plant.GetJointByName(name)
        joint.set_translation(plant_context, float(value))
        joint.set_translation_rate(plant_context, 0.0)
        joint.Lock(plant_context)
    if specimen.recoil_joint_name is not None:
        joint = plant.GetJointByName(specimen.recoil_joint_name)
        joint.set_translation(plant_context, 0.0)
        joint.set_translation_rate(plant_context, 0.0)


def probe_side(contact_area_cm2: float) -> float:
    """The side (m) of the square probe of `contact_area_cm2`."""
    if not (math.isfinite(contact_area_cm2) and contact_area_cm2 > 0):
        raise ValueError(f"contact_area_cm2 must be > 0, got {contact_area_cm2}")
    return math.sqrt(contact_area_cm2 * 1e-4)


def add_contact_probe(plant: MultibodyPlant, scene_graph, robot: ModelInstanceIndex, *,
                      contact_area_cm2: float = iso15066.REFERENCE_CONTACT_AREA) -> GeometryId:
    """Puts a flat square probe of `contact_area_cm2` on the tool tip, its face at the TCP normal
    to the tool axis, rigid hydroelastic; removes the bit's own collision geometry (the probe
    encloses the bit's tip). Call before `plant.Finalize()`."""
    if plant.is_finalized():
        raise RuntimeError("add_contact_probe() must be called before plant.Finalize()")
    tool = plant.GetBodyByName(TOOL_BODY, robot)
    tcp = plant.GetFrameByName(cell_model.TCP_FRAME, robot)
    X_TP = tcp.GetFixedPoseInBodyFrame() @ RigidTransform([0.0, 0.0, -PROBE_LENGTH / 2])
    side = probe_side(contact_area_cm2)
    shape = Box(side, side, PROBE_LENGTH)
    inspector = scene_graph.model_inspector()
    for geometry_id in inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(tool.index()),
                                               Role.kProximity):
        if inspector.GetName(geometry_id).rsplit("::", 1)[-1] == TOOL_TIP_GEOMETRY:
            scene_graph.RemoveRole(plant.get_source_id(), geometry_id, Role.kProximity)
    plant.RegisterVisualGeometry(tool, X_TP, shape, "contact_probe",
                                 np.array(PROBE_RGBA))
    return plant.RegisterCollisionGeometry(tool, X_TP, shape, "contact_probe",
                                           body_compliance.robot_proximity_properties(shape))


def exclude_collisions(plant: MultibodyPlant, scene_graph, bodies_a, bodies_b) -> None:
    """Filters out every contact between the geometries of two lists of bodies."""
    set_a = plant.CollectRegisteredGeometries(list(bodies_a))
    set_b = plant.CollectRegisteredGeometries(list(bodies_b))
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(set_a, set_b))


def instance_bodies(plant: MultibodyPlant, instance: ModelInstanceIndex) -> list:
    return [plant.get_body(i) for i in plant.GetBodyIndices(instance)]


def contact_half_period(mass: float, spring_constant: float) -> float:
    """pi sqrt(m / k) (s): the duration of a linear-spring contact of a mass m (the reduced mass)."""
    return math.pi * math.sqrt(mass / spring_constant)
