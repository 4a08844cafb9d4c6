"""The registry of safety approaches: every approach the screwing study can run, by name.

Each entry is an `approach_base.Approach` in a file of its own: the HRSF on ground-truth perception
(`oracle_<method>`) and with the trained networks in the loop (`<method>`), the laser scanner, no
additional safety system, and the safety logic switched off. `build_hrsf_screwing_diagram` asks the
method's approach to add its blocks; the coverage check and the judge ask it for its sensor's area
and its declared reaction. A new approach is one file with an `Approach` subclass and one line in
`REGISTERED`.
"""

from __future__ import annotations

import importlib

from hrsf_drake.safety_methods import SafetyKind, SafetyMethod
from hrsf_drake.diagrams.approach_base import Approach

# One line per approach: "<module>:<Approach subclass>", in the order of the study's tables.
REGISTERED = (
    "hrsf_drake.diagrams.approach_hrsf:OracleApproach",
    "hrsf_drake.diagrams.approach_hrsf:NetworkApproach",
    "hrsf_drake.diagrams.approach_scanner:LaserScannerApproach",
    "hrsf_drake.diagrams.approach_constant:NoSafetyApproach",
    "hrsf_drake.diagrams.approach_constant:SafetyOffApproach",
    "hrsf_drake.diagrams.approach_constant:HumanAbsentApproach",
)


def _load(entry: str) -> Approach:
    module, name = entry.split(":")
    approach = getattr(importlib.import_module(module), name)()
    if not isinstance(approach, Approach):
        raise TypeError(f"{entry} is not an approach_base.Approach")
    return approach


REGISTRY: tuple[Approach, ...] = tuple(_load(entry) for entry in REGISTERED)

_BY_KIND = {approach.kind: approach for approach in REGISTRY}
_BY_NAME = {method.name: method for approach in REGISTRY for method in approach.methods()}

# The study's default approaches (the oracles, the laser scanner, no safety), in registry order.
DEFAULT_METHODS = tuple(m.name for a in REGISTRY if a.in_default_study for m in a.methods())
# The trained networks in the loop (slower: every frame is rendered and inferred).
MODEL_METHODS = tuple(m.name for m in _BY_KIND[SafetyKind.MODEL].methods())


def all_method_names() -> tuple[str, ...]:
    """Every approach's name: the default ones first, then the others in registry order."""
    return DEFAULT_METHODS + tuple(name for name in _BY_NAME if name not in DEFAULT_METHODS)


def parse_method(name: str) -> SafetyMethod:
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f"unknown safety method {name!r}; expected one of "
                         f"{list(all_method_names())}") from None


def approach_of(method: SafetyMethod) -> Approach:
    """The registered approach of `method`'s kind."""
    return _BY_KIND[method.kind]


def paper_key(name: str) -> str | None:
    """The key of the paper's Table cycle row for an approach (`sims/results/paper_reference.yaml`):
    its perception method's (an oracle or a network stands for that method), else its own name;
    None for a name the registry lacks."""
    try:
        method = parse_method(name)
    except ValueError:
        return None
    return method.perception.value if method.perception is not None else method.name
