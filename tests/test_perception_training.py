"""Training the perception networks: domain randomisation of the frames, and resumable training
(a checkpoint that a stopped run continues from, refused when the settings differ)."""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import numpy as np
import pytest
import torch

from hrsf_drake.perception import domain_randomisation as dr
from hrsf_drake.perception import training
from hrsf_drake.perception.extraction import KEYPOINT_NAMES
from hrsf_drake.perception.methods import Method


def _frame(rng, h=64, w=96):
    color = np.full((h, w, 3), 120, np.uint8)
    parts = np.zeros((h, w), np.uint8)
    parts[10:50, 30:50] = 1
    parts[20:40, 50:60] = 5
    color[parts > 0] = (200, 40, 40)
    return color, parts


def _frames(n=6, h=64, w=96) -> training.Frames:
    rng = np.random.default_rng(0)
    colors, parts = zip(*(_frame(rng, h, w) for _ in range(n)))
    k = len(KEYPOINT_NAMES)
    return training.Frames(color=np.stack(colors), parts=np.stack(parts),
                           box=np.tile(np.array([30, 10, 59, 49], np.float32), (n, 1)),
                           kp_uv=np.zeros((n, k, 2), np.float32),
                           kp_visible=np.zeros((n, k), bool), pose_class=np.zeros(n, np.int64))


def test_textures_are_reproducible_and_varied():
    a = dr.procedural_texture(np.random.default_rng(1), 40, 60)
    b = dr.procedural_texture(np.random.default_rng(1), 40, 60)
    assert a.shape == (40, 60, 3) and a.dtype == np.uint8
    np.testing.assert_array_equal(a, b)
    rng = np.random.default_rng(2)
    textures = [dr.procedural_texture(rng, 40, 60) for _ in range(12)]
    # Not flat, and not all alike: the point is to vary what the renderer keeps flat.
    assert min(t.std() for t in textures) > 3.0
    means = np.array([t.reshape(-1, 3).mean(axis=0) for t in textures])
    assert means.std(axis=0).min() > 10.0


def test_photo_textures_come_from_real_photographs_without_people():
    assert not {"astronaut", "camera"} & set(dr.REAL_PHOTOS)  # the sim-to-real test images
    a = dr._photo_texture(np.random.default_rng(6), 48, 80)
    np.testing.assert_array_equal(a, dr._photo_texture(np.random.default_rng(6), 48, 80))
    assert a.shape == (48, 80, 3) and a.std() > 3.0
    # Every kind of texture is drawn (the first draw of `procedural_texture` picks the kind).
    kinds = {dr.TEXTURE_KINDS[int(np.random.default_rng(s).integers(len(dr.TEXTURE_KINDS)))]
             for s in range(40)}
    assert kinds == set(dr.TEXTURE_KINDS)


def test_background_replacement_keeps_the_person_and_changes_the_rest():
    rng = np.random.default_rng(3)
    color, parts = _frame(rng)
    out = dr.replace_background(rng, color, parts)
    person = parts > 0
    np.testing.assert_array_equal(out[person], color[person])
    assert np.mean(np.any(out[~person] != color[~person], axis=1)) > 0.5


def test_person_modulation_keeps_the_background_and_the_outline():
    rng = np.random.default_rng(4)
    color, parts = _frame(rng)
    out = dr.modulate_person(rng, color, parts)
    person = parts > 0
    np.testing.assert_array_equal(out[~person], color[~person])
    assert np.mean(np.any(out[person] != color[person], axis=1)) > 0.5
    assert out[person].astype(float).std() > 5.0


def test_randomise_follows_its_probabilities():
    rng = np.random.default_rng(5)
    color, parts = _frame(rng)
    same = dr.randomise(rng, color, parts, background_probability=0.0, person_probability=0.0)
    np.testing.assert_array_equal(same, color)
    changed = dr.randomise(rng, color, parts, background_probability=1.0, person_probability=1.0)
    assert np.any(changed[parts == 0] != color[parts == 0])
    assert np.any(changed[parts > 0] != color[parts > 0])
    grey = dr.randomise(rng, color, parts, background_probability=0.0, person_probability=0.0,
                        grey_probability=1.0)
    assert np.all(grey[..., 0] == grey[..., 1]) and np.all(grey[..., 1] == grey[..., 2])
    assert np.any(grey != color)


def _closeup(seed, probability=1.0):
    rng = np.random.default_rng(seed)
    color, parts = _frame(rng)
    k = len(KEYPOINT_NAMES)
    uv = np.full((k, 2), np.nan)
    visible = np.zeros(k, bool)
    uv[0], visible[0] = (40.0, 12.0), True  # on the person, near its top
    uv[1], visible[1] = (45.0, 48.0), True  # on the person, at its bottom
    return parts, training.augment(rng, color, parts, uv, visible, closeup_probability=probability)


def test_a_closeup_fills_the_frame_with_the_person_and_moves_the_keypoints_with_it():
    h = 64  # `_frame`'s person is 40 of 64 rows tall, its top at row 10
    for seed in range(8):
        _, (color, parts, uv, visible) = _closeup(seed)
        rows = np.nonzero(np.any(parts > 0, axis=1))[0]
        # Magnified 0.9 to 2.2 frame heights (at least 1.44 times): the top near the frame's top,
        # the person reaching the bottom (or 57 rows below the top, at the least magnification).
        assert rows.min() <= 0.2 * (h - 1) + 1
        assert rows.max() >= min(h - 1, rows.min() + 1.44 * 40 - 2)
        # The person's pixels moved with the mask (bilinear colours blend at the outline only).
        assert np.mean(np.all(color[parts > 0] == (200, 40, 40), axis=1)) > 0.9
        # The top keypoint stays on the person; the bottom one is on it or out of the frame.
        assert visible[0]
        x, y = np.round(uv[0]).astype(int)
        assert parts[y, x] > 0
        if visible[1]:
            x, y = np.round(uv[1]).astype(int)
            assert parts[y, x] > 0
    # Without close-ups the frame keeps the old random scale (0.75 to 1.3): never this large.
    heights = [np.ptp(np.nonzero(_closeup(seed, 0.0)[1][1])[0]) + 1 for seed in range(8)]
    assert max(heights) <= 1.3 * 40 + 2


def test_a_frame_without_a_person_has_no_closeup():
    assert dr.closeup_view(np.random.default_rng(0), None, (20, 30)) is None
    color, parts = np.full((20, 30, 3), 90, np.uint8), np.zeros((20, 30), np.uint8)
    k = len(KEYPOINT_NAMES)
    out, out_parts, _, visible = training.augment(
        np.random.default_rng(0), color, parts, np.zeros((k, 2)), np.zeros(k, bool),
        closeup_probability=1.0)
    assert out.shape == color.shape and not out_parts.any() and not visible.any()


def _config(tmp_path, **overrides) -> training.TrainConfig:
    values = dict(method=Method.BODY_SEGMENTATION, time_budget=4.0, batch_size=2, threads=1,
                  background_probability=0.5, person_texture_probability=0.5,
                  checkpoint=tmp_path / "body_segmentation.ckpt", checkpoint_every=0.0,
                  log_every=1)
    values.update(overrides)
    return training.TrainConfig(**values)


class _Stop(Exception):
    pass


def test_a_stopped_run_resumes_from_its_checkpoint(tmp_path):
    frames = _frames()
    config = _config(tmp_path)
    seen = []

    def stop_after_three(message):
        seen.append(message)
        if len(seen) == 3:
            raise _Stop

    with pytest.raises(_Stop):
        training.train(config, frames, progress=stop_after_three)
    saved = torch.load(config.checkpoint, weights_only=True)
    assert saved["step"] >= 2 and 0 < saved["elapsed"] < config.time_budget
    resumed = []
    result = training.train(config, frames, progress=resumed.append)
    assert resumed[0].startswith(f"body_segmentation: resumed {config.checkpoint} at step "
                                 f"{saved['step']}")
    # The step count and the clock go on from the checkpoint: the budget is spent once in all.
    assert result.steps > saved["step"]
    assert result.seconds == pytest.approx(config.time_budget, abs=1.5)
    assert result.loss_log[0][0] == 1  # the log kept the steps of the stopped run
    # A finished run's checkpoint gives its network back without training on.
    again = training.train(config, frames, progress=None)
    assert again.steps == result.steps
    for a, b in zip(again.net.state_dict().values(), result.net.state_dict().values()):
        torch.testing.assert_close(a, b)


def test_a_checkpoint_of_other_settings_or_no_checkpoint_is_refused(tmp_path):
    frames = _frames()
    config = _config(tmp_path, time_budget=1.0)
    training.train(config, frames, progress=None)
    with pytest.raises(ValueError, match=r"body_segmentation\.ckpt was made with other settings.*"
                                         r"learning_rate"):
        training.train(_config(tmp_path, time_budget=1.0, learning_rate=1e-3), frames,
                       progress=None)
    config.checkpoint.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match=r"body_segmentation\.ckpt: not a readable training"):
        training.train(config, frames, progress=None)


def test_a_cpu_clock_budget_does_not_count_time_spent_waiting(tmp_path):
    import time
    frames = _frames()
    config = _config(tmp_path, time_budget=1.0, clock="cpu", checkpoint=None)
    t0 = time.perf_counter()
    result = training.train(config, frames, progress=lambda message: time.sleep(0.1))
    wall = time.perf_counter() - t0
    # Each logged step slept 0.1 s of wall time that the CPU budget did not count.
    assert result.seconds == pytest.approx(1.0, abs=0.5)
    assert wall > result.seconds + 0.1 * result.steps * 0.8
    with pytest.raises(ValueError, match="clock"):
        made = _config(tmp_path, time_budget=1.0)
        training.train(made, frames, progress=None)
        training.train(_config(tmp_path, time_budget=1.0, clock="cpu"), frames, progress=None)
