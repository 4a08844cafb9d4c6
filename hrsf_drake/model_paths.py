"""Where the project's models live, and the one helper that makes them resolvable by Drake's parser.

The folder `models/` is a ROS-style package named `hrsf_models` (see `models/package.xml`). It is
installed as the Python package `hrsf_drake.models`, so the same URLs work from an editable install
and from a built wheel: `package://hrsf_models/iiwa7/iiwa7.urdf`.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

PACKAGE_NAME = "hrsf_models"

IIWA_URL = f"package://{PACKAGE_NAME}/iiwa7/iiwa7.urdf"
UR5E_URL = f"package://{PACKAGE_NAME}/ur5e/ur5e.urdf"
CELL_URL = f"package://{PACKAGE_NAME}/cell/cell.urdf"
MANNEQUIN_URL = f"package://{PACKAGE_NAME}/mannequin/mannequin.urdf"


def models_dir() -> Path:
    """The folder holding `package.xml` and the models."""
    path = Path(str(importlib.resources.files("hrsf_drake.models")))
    if not (path / "package.xml").is_file():
        raise FileNotFoundError(
            f"the models package is incomplete: {path / 'package.xml'} is missing; "
            "reinstall hrsf_drake")
    return path


def resolve_url(url: str) -> Path:
    """The file behind a `package://hrsf_models/...` URL, without Drake (for plain-Python readers)."""
    prefix = f"package://{PACKAGE_NAME}/"
    if not url.startswith(prefix):
        raise ValueError(f"{url!r} is not a {prefix}... URL")
    path = models_dir() / url[len(prefix):]
    if not path.is_file():
        raise FileNotFoundError(f"model file {path} (from {url}) does not exist")
    return path


def configure_parser(parser) -> None:
    """Registers the `hrsf_models` package with a `pydrake.multibody.parsing.Parser`."""
    package_map = parser.package_map()
    if not package_map.Contains(PACKAGE_NAME):
        package_map.Add(PACKAGE_NAME, str(models_dir()))
