"""The registry of perception methods: one module per method, one line per method in `REGISTERED`.

Each entry names a module of this package that defines `SPEC`, a `base.MethodSpec` holding all
that is particular to the method: its network head, training targets and loss, decoding, 3D
extraction rule, validation scores, and which true points its oracle and its accuracy evaluation
use. The stage modules (`networks`, `training`, `inference`, `evaluation`, the oracle) ask
`spec(method)` and never branch on the method.

The names are the methods' identities: `methods.Method` is derived from `REGISTERED` (its value is
the name, its member the name in capitals), and the weights file is `<name>.pt`. A new method is
one module here and one line below (and its presets: a row of the paper's table in
`methods.PAPER_PRESETS` and of `models/perception/measured_presets.json`, which are data).

The modules are imported on first use, so that `methods.Method` stays free of torch.
"""

from __future__ import annotations

import functools
import importlib

# One line per method: a module of this package with a `SPEC`, in the order of the tables.
# The paper's four, as networks this project trains on renders of the mannequin:
TRAINED = (
    "body_recognition",
    "body_segmentation",
    "pose_estimation",
    "body_part_segmentation",
)
# The real-world pretrained backend (mediapipe's models, `realworld_base`), beside three of them:
REAL_WORLD = (
    "realworld_body_segmentation",
    "realworld_pose_estimation",
    "realworld_body_part_segmentation",
)
REGISTERED = TRAINED + REAL_WORLD


@functools.cache
def spec(name: str):
    """The `base.MethodSpec` of the registered method `name` (a `Method` or its value)."""
    name = getattr(name, "value", name)
    if name not in REGISTERED:
        raise ValueError(f"unknown perception method {name!r}; expected one of {list(REGISTERED)}")
    from hrsf_drake.perception.method_specs.base import MethodSpec

    found = getattr(importlib.import_module(f"{__name__}.{name}"), "SPEC", None)
    if not isinstance(found, MethodSpec) or found.name != name:
        raise TypeError(f"{__name__}.{name}.SPEC must be a MethodSpec named {name!r}")
    return found
