"""The perception method registry (hrsf_drake/perception/method_specs): one module per method."""

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import pytest

from hrsf_drake.perception import method_specs
from hrsf_drake.perception.method_specs.base import MethodSpec, TruthPoints
from hrsf_drake.perception.methods import PAPER_METHODS, PAPER_PRESETS, REAL_WORLD_METHODS, Method
from hrsf_drake.perception.networks import PerceptionNet


def test_method_is_derived_from_the_registry_in_its_order():
    assert [m.value for m in Method] == list(method_specs.REGISTERED)
    assert [m.name for m in Method] == [n.upper() for n in method_specs.REGISTERED]
    assert set(PAPER_PRESETS) == set(PAPER_METHODS)
    assert PAPER_METHODS + REAL_WORLD_METHODS == tuple(Method)
    assert [m.pretrained for m in Method] == [False] * 4 + [True] * 3


@pytest.mark.parametrize("method", PAPER_METHODS, ids=lambda m: m.value)
def test_each_spec_is_named_for_its_method_and_builds_its_head(method):
    spec = method.spec
    assert isinstance(spec, MethodSpec) and spec.name == method.value
    assert method_specs.spec(method.value) is spec
    assert isinstance(spec.truth_points, TruthPoints) and isinstance(spec.per_region, bool)
    net = PerceptionNet(method)
    last = net.head if hasattr(net.head, "out_channels") else net.head[-1]
    assert last.out_channels == spec.output_channels and net.stride == spec.stride


def test_the_paper_methods_rules():
    assert [m.per_region for m in PAPER_METHODS] == [False, False, True, True]
    keypoint_methods = [m for m in Method if m.spec.truth_points is TruthPoints.KEYPOINTS]
    assert keypoint_methods == [Method.POSE_ESTIMATION, Method.REALWORLD_POSE_ESTIMATION]


@pytest.mark.parametrize("method", REAL_WORLD_METHODS, ids=lambda m: m.value)
def test_each_real_world_method_shares_its_paper_methods_rules_and_is_not_trained(method):
    spec = method.spec
    assert spec.pretrained and spec.name == method.value
    assert spec.kind.name == method.value.removeprefix("realworld_")
    assert (spec.per_region, spec.truth_points) == (spec.kind.per_region, spec.kind.truth_points)
    with pytest.raises(TypeError, match="not trained here"):
        spec.targets(None, [], [], [])


def test_an_unknown_method_is_refused():
    with pytest.raises(ValueError, match="unknown perception method 'boxes'"):
        method_specs.spec("boxes")
    with pytest.raises(ValueError, match="unknown perception method"):
        Method.parse("boxes")
