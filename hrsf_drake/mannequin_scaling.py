"""The worker's body height: the mannequin scaled uniformly to a stature in [1.50, 1.95] m.

The committed model (`models/mannequin/mannequin.urdf`) is a 1.75 m, 75 kg adult
(`REFERENCE_STATURE`). A worker of stature H is that model scaled by s = H / 1.75 about the base
frame (soles on the floor), every part alike (geometric similarity):

- lengths x s: every joint, inertial, visual and collision origin, every keypoint frame, every
  geometry's size (box size, sphere/cylinder/capsule radius and length, ellipsoid semi-axes), and
  the travel limits of the prismatic joint inside the body (`BODY_PRISMATIC_JOINTS`:
  `pelvis_height`; the base's `base_x`/`base_y` travel is the cell's, unscaled);
- masses x s^3 (the same density), rotational inertias x s^5 (mass x length^2);
- angles, joint velocity limits and effort limits are kept.

Source of the rule: body-segment parameters of the standard tables (D. A. Winter, Biomechanics
and Motor Control of Human Movement, 4th ed., 2009, Table 4.1; de Leva 1996) are given as
fractions of stature (lengths) and of body mass (masses), with segment densities and radii of
gyration as fractions of segment length that do not depend on the person: that is exactly this
scaling once body mass follows s^3 (constant density). The resulting masses (47 kg at 1.50 m,
104 kg at 1.95 m) lie within the adult range of ANSUR II (2012); a population that wants the
survey's looser mass-stature relation (about s^2, the body-mass index) would need breadths that do
not scale with stature, which this model does not have. Effort limits are the reference worker's:
the physical worker's strength (`human.physical_effort_scale`) is set in the scenario, not by body
size.

What the safety logic takes from the body, and why it stays conservative:
- Z_d's body radius around keypoints (`keypoint_radius`, `diagrams/ssm_terms.py`) is computed on
  the model of the run's stature, so it is the worker's own r (x s): a 1.95 m worker gets its larger
  r, never the 1.75 m one's (that would be too small for it); a 1.50 m worker its smaller one. (A
  cell configured once for a population would take r at `MAX_STATURE`; no scenario field does
  that yet.)
- C (ISO 13855, `ssm_bounds.detection_capability`) depends on the camera's detection capability d
  alone, with the standard's thresholds (14 mm, 40 mm) for any adult's fingers and hands: it
  assumes no body size, so it does not scale.
- Everything measured on the worker (the oracle's keypoints and surface points, the scanner's
  shapes, the judge's distances, the cameras' images, the physical worker's contacts) reads the
  scaled model's frames and geometries, so it follows the stature with nothing to configure.

`scaled_posture` scales the lengths of a posture (the `pelvis_height` of sitting or crouching), so
that a smaller worker sits lower with the same joint angles. At s = 1 everything is the reference
exactly (a product with 1.0 is exact, and the committed URDF is loaded as it is).

Plain Python (ElementTree): no Drake.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping

from hrsf_drake import model_paths

REFERENCE_STATURE = 1.75  # m, the committed model (make_mannequin.py's STATURE)
MIN_STATURE = 1.50  # m
MAX_STATURE = 1.95  # m
# The prismatic joints whose position is a length of the body (scaled); the others move the base.
BODY_PRISMATIC_JOINTS = ("pelvis_height",)

_DRAKE_NS = "http://drake.mit.edu"
# Geometry element -> its length attributes (URDF and Drake's extensions).
_GEOMETRY_LENGTHS = {
    "box": ("size",),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
    f"{{{_DRAKE_NS}}}capsule": ("radius", "length"),
    f"{{{_DRAKE_NS}}}ellipsoid": ("a", "b", "c"),
}
_INERTIA_ATTRIBUTES = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def check_stature(stature: float) -> float:
    """`stature` (m) if it is in [MIN_STATURE, MAX_STATURE], else ValueError."""
    if not (math.isfinite(stature) and MIN_STATURE <= stature <= MAX_STATURE):
        raise ValueError(f"stature must be in [{MIN_STATURE}, {MAX_STATURE}] m, got {stature}")
    return float(stature)


def stature_scale(stature: float) -> float:
    """s = stature / REFERENCE_STATURE (exactly 1.0 for the reference)."""
    return check_stature(stature) / REFERENCE_STATURE


def scaled_posture(posture: Mapping[str, float], stature: float) -> dict[str, float]:
    """`posture` (joint name -> position) for a worker of `stature`: the positions of
    `BODY_PRISMATIC_JOINTS` (m) scaled by s, angles kept."""
    s = stature_scale(stature)
    return {name: value * s if name in BODY_PRISMATIC_JOINTS else value
            for name, value in posture.items()}


def _scale_attribute(element: ET.Element, name: str, factor: float) -> None:
    text = element.get(name)
    if text is None:
        raise ValueError(f"mannequin URDF: <{element.tag}> has no {name!r} to scale")
    element.set(name, " ".join(format(float(x) * factor, ".9g") for x in text.split()))


def scale_urdf(text: str, s: float) -> str:
    """The URDF `text` of the mannequin scaled by `s` (module docstring). Raises ValueError for a
    geometry it does not know how to scale (so that a new shape is not left at full size)."""
    ET.register_namespace("drake", _DRAKE_NS)
    root = ET.fromstring(text)
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            for origin in inertial.iter("origin"):
                _scale_attribute(origin, "xyz", s)
            _scale_attribute(inertial.find("mass"), "value", s**3)
            inertia = inertial.find("inertia")
            for name in _INERTIA_ATTRIBUTES:
                _scale_attribute(inertia, name, s**5)
        for role in ("visual", "collision"):
            for element in link.iter(role):
                for origin in element.iter("origin"):
                    _scale_attribute(origin, "xyz", s)
                for geometry in element.find("geometry"):
                    if geometry.tag not in _GEOMETRY_LENGTHS:
                        raise ValueError(f"mannequin URDF: cannot scale geometry <{geometry.tag}>")
                    for name in _GEOMETRY_LENGTHS[geometry.tag]:
                        _scale_attribute(geometry, name, s)
    for joint in root.iter("joint"):
        for origin in joint.iter("origin"):
            _scale_attribute(origin, "xyz", s)
        if joint.get("name") in BODY_PRISMATIC_JOINTS:
            limit = joint.find("limit")
            _scale_attribute(limit, "lower", s)
            _scale_attribute(limit, "upper", s)
    for frame in root.iter("frame"):
        _scale_attribute(frame, "xyz", s)
    return ET.tostring(root, encoding="unicode")


@functools.cache
def scaled_mannequin_urdf(stature: float) -> str:
    """The URDF text of the mannequin of `stature` (m); the committed file's text as it is at the
    reference stature."""
    reference = model_paths.resolve_url(model_paths.MANNEQUIN_URL).read_text()
    s = stature_scale(stature)
    return reference if s == 1.0 else scale_urdf(reference, s)
