import json

import pytest

from hrsf_drake import iso15066, speed_presets
from hrsf_drake.body_regions import BodyRegion as R
from hrsf_drake.iso15066 import iiwa_pfl_robot


def test_paper_preset_is_the_papers_table():
    preset = speed_presets.paper_preset()
    expected_mm_s = {R.SKULL_FOREHEAD: 50, R.HANDS: 100, R.LOWER_ARMS: 100, R.CHEST: 100,
                     R.UPPER_ARMS: 100, R.THIGHS: 200, R.LOWER_LEGS: 50}
    for region, mm_s in expected_mm_s.items():
        assert preset.speed(region) == pytest.approx(mm_s / 1000)
    # Regions the paper does not name get its most restrictive value.
    assert preset.filled == {R.FACE, R.NECK, R.BACK_SHOULDERS, R.ABDOMEN, R.PELVIS}
    for region in preset.filled:
        assert preset.speed(region) == pytest.approx(0.05)
    assert preset.most_restrictive == pytest.approx(0.05)
    assert preset.speed(None) == pytest.approx(0.05)


def test_iso_preset_follows_the_formulas_for_the_authored_iiwa():
    preset = speed_presets.iso_preset()
    robot = iiwa_pfl_robot()
    for region in R:
        limit = iso15066.allowed_speed(robot, region, iso15066.Contact.QUASI_STATIC)
        assert preset.speed(region) == limit.speed
    # The face (65 N on 75 N/mm) is the most restrictive region of the ISO table.
    assert preset.most_restrictive == preset.speed(R.FACE)


def test_preset_json_round_trip_and_errors(tmp_path):
    preset = speed_presets.paper_preset()
    path = tmp_path / "p.json"
    path.write_text(json.dumps(preset.to_json()))
    loaded = speed_presets.preset_by_name(str(path))
    assert dict(loaded.speeds) == dict(preset.speeds)
    data = preset.to_json()
    del data["speeds_m_per_s"]["neck"]
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="neck"):
        speed_presets.SpeedPreset.load(path)
    data = preset.to_json()
    data["speeds_m_per_s"]["hands"] = -1
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="hands"):
        speed_presets.SpeedPreset.load(path)
    path.write_text("{not json")
    with pytest.raises(ValueError, match="cannot read"):
        speed_presets.SpeedPreset.load(path)
    with pytest.raises(ValueError, match="unknown speed preset"):
        speed_presets.preset_by_name("fast")


def test_simulated_preset_is_committed_for_every_region():
    preset = speed_presets.preset_by_name("simulated")
    assert preset.name == "simulated" and "contact_forces.py" in preset.source
    assert set(preset.speeds) == set(R) and not preset.filled
    # It is the file the study wrote, as a plain preset file too.
    assert dict(speed_presets.preset_by_name(str(speed_presets.simulated_preset_file())).speeds) \
        == dict(preset.speeds)


def test_missing_simulated_preset_says_how_to_make_it(tmp_path, monkeypatch):
    monkeypatch.setattr(speed_presets, "simulated_preset_file", lambda: tmp_path / "none.json")
    with pytest.raises(ValueError, match="--write-preset"):
        speed_presets.preset_by_name("simulated")
