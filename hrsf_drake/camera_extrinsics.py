"""A real camera's pose in the cell, X_WC, from a YAML extrinsics file.

The file holds the pose of the colour camera's optical frame C in the world W (Drake's and the
RealSense SDK's camera convention: x right, y down, z out of the lens), with the translation in m
and the rotation as roll-pitch-yaw in degrees (Drake's RollPitchYaw: R = Rz(yaw) Ry(pitch) Rx(roll))
or as a unit quaternion (w, x, y, z), not both:

    translation: [2.4, -1.9, 2.1]        # p_WC, m
    rpy_deg: [-120.0, 0.0, 55.0]         # or: quaternion_wxyz: [w, x, y, z]

Loaded with Drake's typed loader (`config_loading.load_typed`): an unknown key, a wrong type or a
bad value is an error that names the file and the field. No Diagram building here.
"""

import dataclasses
import math
import typing
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from hrsf_drake.config_loading import ConfigError, load_typed, read_yaml, require


@dataclasses.dataclass
class CameraExtrinsics:
    """X_WC: the pose of the colour camera's optical frame in the world."""

    translation: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy_deg: typing.Optional[list[float]] = None
    quaternion_wxyz: typing.Optional[list[float]] = None

    def validate(self):
        require(len(self.translation) == 3 and all(math.isfinite(v) for v in self.translation),
                "translation", f"needs 3 finite numbers (m), got {self.translation}")
        require((self.rpy_deg is None) != (self.quaternion_wxyz is None), "rpy_deg",
                "give exactly one of rpy_deg and quaternion_wxyz")
        if self.rpy_deg is not None:
            require(len(self.rpy_deg) == 3 and all(math.isfinite(v) for v in self.rpy_deg),
                    "rpy_deg", f"needs 3 finite angles (degrees), got {self.rpy_deg}")
        else:
            q = np.asarray(self.quaternion_wxyz, dtype=float)
            require(q.shape == (4,) and np.all(np.isfinite(q)), "quaternion_wxyz",
                    f"needs 4 finite numbers (w, x, y, z), got {self.quaternion_wxyz}")
            require(abs(np.linalg.norm(q) - 1.0) < 1e-6, "quaternion_wxyz",
                    f"must be a unit quaternion, its norm is {np.linalg.norm(q):.6f}")

    def X_WC(self) -> RigidTransform:
        if self.rpy_deg is not None:
            rotation = RotationMatrix(RollPitchYaw(np.radians(self.rpy_deg)))
        else:
            rotation = RotationMatrix(Quaternion(np.asarray(self.quaternion_wxyz, dtype=float)))
        return RigidTransform(rotation, np.asarray(self.translation, dtype=float))

    @classmethod
    def from_pose(cls, X_WC: RigidTransform) -> "CameraExtrinsics":
        """The extrinsics of a pose, as a unit quaternion (exact to round-off)."""
        q = X_WC.rotation().ToQuaternion()
        return cls(translation=[float(v) for v in X_WC.translation()],
                   quaternion_wxyz=[float(q.w()), float(q.x()), float(q.y()), float(q.z())])

    def to_yaml(self) -> str:
        lines = [f"translation: [{', '.join(repr(v) for v in self.translation)}]"]
        if self.rpy_deg is not None:
            lines.append(f"rpy_deg: [{', '.join(repr(v) for v in self.rpy_deg)}]")
        else:
            lines.append(f"quaternion_wxyz: [{', '.join(repr(v) for v in self.quaternion_wxyz)}]")
        return "\n".join(lines) + "\n"


def load_extrinsics(path: str | Path) -> CameraExtrinsics:
    """The extrinsics in the YAML file `path`; ConfigError naming the file and the field."""
    path = Path(path)
    read_yaml(path, "the camera extrinsics")  # a missing or unreadable file, named as such
    try:
        return load_typed(CameraExtrinsics, filename=path)
    except ConfigError as e:
        message = str(e)
        if not message.startswith(str(path)):
            message = f"{path}: {message}"
        raise ConfigError(message) from None
