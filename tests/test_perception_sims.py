"""The perception scripts in their short modes: dataset rendering, training, the accuracy and latency
studies and the preset file they make."""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import json

import numpy as np
import pytest
from conftest import load_sim

from hrsf_drake.perception import dataset as dataset_io
from hrsf_drake.perception import extraction
from hrsf_drake.perception.methods import Method, PresetError, load_measured_presets
from hrsf_drake.perception.weights import load_model


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("dataset")
    stats = load_sim("render_dataset").run(out=out, frames=4, shard_size=2, seed=3,
                                          progress=False)
    assert len(stats.shards_written) == 2
    return out


def test_dataset_is_sharded_resumable_and_consistent(small_dataset):
    render = load_sim("render_dataset")
    again = render.run(out=small_dataset, frames=4, shard_size=2, seed=3, progress=False)
    assert again.shards_written == [] and len(again.shards_skipped) == 2
    with pytest.raises(dataset_io.DatasetError, match="other settings"):
        render.run(out=small_dataset, frames=4, shard_size=2, seed=4, progress=False)
    data = dataset_io.load_shards(dataset_io.shard_files(small_dataset))
    k = dataset_io.intrinsics_of(data)
    assert data["color"].shape == (4, 240, 424, 3) and data["parts"].max() <= 12
    for i in range(4):
        person = data["parts"][i] > 0
        if not person.any():
            assert np.all(np.isnan(data["box"][i]))
            continue
        rows, cols = np.nonzero(person)
        np.testing.assert_array_equal(data["box"][i], [cols.min(), rows.min(), cols.max(),
                                                       rows.max()])
        # The whole-body closest point is one of the person's pixels, back-projected.
        p_C = extraction.to_camera(data["closest_W"][i, 0], data["X_WC"])[0]
        u, v = k.project(p_C)[0]
        assert person[int(round(v)), int(round(u))]
        depth = dataset_io.depth_from_mm(data["depth_mm"][i])
        assert depth[int(round(v)), int(round(u))] == pytest.approx(p_C[2], abs=0.002)
        # Visible keypoints lie on the person (or within a few pixels of its silhouette).
        for (ku, kv) in data["kp_uv"][i][data["kp_visible"][i]]:
            r0, c0 = int(round(kv)), int(round(ku))
            assert person[max(r0 - 4, 0):r0 + 5, max(c0 - 4, 0):c0 + 5].any()


def test_training_script_writes_loadable_weights(small_dataset, tmp_path):
    train = load_sim("train_perception")
    results = train.run(data=small_dataset, out=tmp_path, methods=[Method.POSE_ESTIMATION],
                        time_budget=1.0, max_train_frames=2, max_validation_frames=2,
                        validation_fraction=0.5, progress=None, command="pytest")
    model = load_model(results[0].path, Method.POSE_ESTIMATION)
    assert model.metadata["command"] == "pytest" and model.metadata["training"]["steps"] >= 1
    assert "pck@0.1" in model.metadata["validation"]
    summary = json.loads((tmp_path / "training_summary.json").read_text())
    assert list(summary["methods"]) == ["pose_estimation"]


def test_accuracy_latency_and_presets_in_quick_mode(tmp_path):
    accuracy = load_sim("perception_accuracy")
    assert accuracy.main(["--quick", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "accuracy.json").read_text())["report"]
    assert set(report) == {m.value for m in Method}
    assert "Δx" in (tmp_path / "accuracy.md").read_text()
    latency = load_sim("perception_latency")
    assert latency.main(["--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "latency.json").read_text())
    for method in Method:
        entry = data["methods"][method.value]
        assert entry["latency_max"] >= entry["latency_mean"] > entry["t_adj"] + entry["t_cap"]
        assert entry["s_h"] == pytest.approx(1.6 * entry["latency_max"])
    presets = load_sim("perception_presets")
    path = presets.run(accuracy=tmp_path / "accuracy.json", latency=tmp_path / "latency.json",
                       out=tmp_path / "presets.json")
    loaded = load_measured_presets(path)
    assert set(loaded) == set(Method)
    assert loaded[Method.POSE_ESTIMATION].max_latency == pytest.approx(
        data["methods"]["pose_estimation"]["latency_max"])


def test_committed_presets_load_and_bad_ones_are_rejected(tmp_path):
    presets = load_measured_presets()
    assert set(presets) == set(Method)
    for preset in presets.values():
        assert preset.source.startswith("measured") and 0 < preset.max_latency < 2
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "hrsf_drake.measured_presets/1", "methods": {}}')
    with pytest.raises(PresetError, match="methods.body_recognition: missing"):
        load_measured_presets(bad)
    entry = {"max_latency": 0.2, "error_bound": [0.1, 0.1]}
    bad.write_text(json.dumps({"format": "hrsf_drake.measured_presets/1",
                               "methods": {m.value: entry for m in Method}}))
    with pytest.raises(PresetError, match="body_recognition.error_bound"):
        load_measured_presets(bad)
    bad.write_text("{not json")
    with pytest.raises(PresetError, match="invalid JSON"):
        load_measured_presets(bad)
    with pytest.raises(PresetError, match="cannot read"):
        load_measured_presets(tmp_path / "absent.json")
