"""The sim-to-real check: real photographs from installed packages, agreement with the real-world
reference models, and the study script."""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import json

import numpy as np
import pytest
from conftest import load_sim

from hrsf_drake.perception import domain_randomisation, package_photos
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.photo_agreement import Reference, agreement


def test_the_photographs_load_with_their_package_versions():
    names = {p.name for p in package_photos.PERSON_PHOTOS}
    assert names == {"astronaut", "camera", "grace_hopper"}
    assert not names & set(domain_randomisation.REAL_PHOTOS)  # never a training background
    for photo in package_photos.PERSON_PHOTOS:
        image = photo.load()
        assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8
        assert min(image.shape[:2]) >= 400 and image.std() > 20
        assert photo.source.startswith(photo.package + " ") and photo.licence in ("CC0",
                                                                                   "public domain")


def _reference():
    mask = np.zeros((100, 80), bool)
    mask[20:80, 20:60] = True  # box (20, 20, 59, 79): longer side 60 -> PCK tolerance 5.9 px
    keypoints = np.array([[30, 30, 0.9], [50, 50, 0.9], [40, 70, 0.1]], float)
    return Reference(mask, keypoints, 0.5)


def test_agreement_against_the_reference():
    ref = _reference()
    half = np.zeros_like(ref.mask)
    half[20:80, 20:40] = True
    summary = {"boxes": [[20, 20, 39, 79]], "person_found": True}
    # Two of the reference's keypoints count (the third is below its threshold): one found close,
    # one found 10 px away, so half agree.
    kp = np.array([[32, 31, 0.8], [60, 50, 0.8], [40, 70, 0.9]], float)
    a = agreement(summary, half, kp, 0.5, ref)
    assert a["mask_iou"] == pytest.approx(0.5) and a["box_iou"] == pytest.approx(0.5)
    assert a["pck"] == pytest.approx(0.5)
    # Keypoints below the method's own threshold do not count.
    kp_weak = kp.copy()
    kp_weak[0, 2] = 0.2
    assert agreement(summary, half, kp_weak, 0.5, ref)["pck"] == 0.0
    # A method that found nobody scores a box IoU of zero; a reference that found nobody gives none.
    assert agreement({"boxes": [], "person_found": False}, None, None, 0.5, ref)["box_iou"] == 0.0
    nobody = Reference(np.zeros_like(ref.mask), None, 0.5)
    assert agreement(summary, half, kp, 0.5, nobody) == {"box_iou": None, "mask_iou": None,
                                                         "pck": None}


def test_the_study_compares_every_method_with_the_references(tmp_path):
    methods = [Method.BODY_RECOGNITION, Method.BODY_SEGMENTATION, Method.POSE_ESTIMATION,
               Method.REALWORLD_BODY_SEGMENTATION, Method.REALWORLD_POSE_ESTIMATION]
    result = load_sim("sim_to_real").run(methods=methods, out=tmp_path)
    rows = result["rows"]
    assert len(rows) == len(methods) * 3
    data = json.loads((tmp_path / "sim_to_real.json").read_text())
    assert data["rows"] == rows
    for r in rows:
        for key in ("box_iou", "mask_iou", "pck"):
            assert r[key] is None or 0.0 <= r[key] <= 1.0
        assert (tmp_path / "overlays" / f"{r['photo']}_{r['method']}.png").is_file()
    # The references agree with themselves wherever they found the person.
    for r in rows:
        if r["method"] == "realworld_body_segmentation" and r["person_found"]:
            assert r["mask_iou"] == 1.0
        if r["method"] == "realworld_pose_estimation" and r["person_found"]:
            assert r["pck"] == 1.0
    assert any(r["person_found"] for r in rows if r["method"].startswith("realworld"))
    # The close-up fine-tune's gain, kept: the committed body recognition's box on the astronaut
    # overlaps the box of the reference's mask by IoU 0.67 (README, sim-to-real table); the
    # weights before it scored 0.05 (a small box on the flag).
    astronaut = next(r for r in rows
                     if r["method"] == "body_recognition" and r["photo"] == "astronaut")
    assert astronaut["person_found"] and astronaut["box_iou"] >= 0.5
    text = (tmp_path / "sim_to_real.md").read_text()
    assert "scikit-image " in text and "matplotlib " in text
    assert text.count("\n| ") == 2 + len(methods) + len(rows)  # two headers, then the rows

