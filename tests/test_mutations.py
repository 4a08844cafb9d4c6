"""Mutation tests: each defect of hrsf_drake/mutations.py is injected alone, and the judge must catch it.

The structural tests check that each mutation really changes the built system in the way it says (so that a
mutation that does nothing cannot pass as "covered"); the episode tests run the fast cases of the matrix
(`sims/mutations.py` has the full one): a mutated system flagged by the judge on an adversarial worker where
the unmutated system, on the same worker and seed, shows zero.
"""

import contextlib
import math

import numpy as np
import pytest

from conftest import ROOT, load_sim
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.diagrams.adversarial_episodes import EpisodeTask, run_episodes
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.mutations import MUTATIONS, NO_MUTATION, Mutation, mutation_by_name, swap_size
from hrsf_drake.perception.types import BodyPoint, PerceptionOutput, PerceptionStatus
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import load_scenario
from hrsf_drake.ssm import TERM_NAMES
from hrsf_drake.systems.region_swap import swap_regions

SCENARIOS = ROOT / "sims" / "scenarios.yaml"
ORACLE = parse_method("oracle_body_part_segmentation")


@pytest.fixture(scope="module")
def setup():
    return prepare_study(load_scenario(filename=SCENARIOS, scenario_name="quick"))


def test_the_catalogue_has_every_defect_of_the_issue():
    names = set(MUTATIONS)
    assert {"latency_plus_20pct", "latency_plus_0.5s", "z_d_halved", "no_person_clear",
            "swap_hands_thighs", "limiter_bypassed", "stale_frames_accepted"} <= names
    assert {f"drop_{term}" for term in TERM_NAMES} <= names
    assert MUTATIONS["latency_plus_20pct"].extra_latency(0.8) == pytest.approx(0.16)
    assert MUTATIONS["latency_plus_0.5s"].extra_latency(0.8) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="unknown mutation 'nope'"):
        mutation_by_name("nope")
    with pytest.raises(ValueError, match="unknown S_p term 'q'"):
        Mutation("bad", "", term_factors=(("q", 0.0),))


def _monitor_terms(parts, context):
    monitor = parts.systems["separation_monitor"]
    return monitor.terms(np.full(13, math.inf))


@pytest.mark.parametrize("name", [f"drop_{t}" for t in TERM_NAMES] + ["z_d_halved"])
def test_a_term_mutation_scales_exactly_that_term(setup, name):
    plain = build_hrsf_screwing_diagram(setup, ORACLE)
    mutated = build_hrsf_screwing_diagram(setup, ORACLE, mutation=MUTATIONS[name])
    before = _monitor_terms(plain, None)
    after = _monitor_terms(mutated, None)
    factors = MUTATIONS[name].factors
    for term in TERM_NAMES:
        np.testing.assert_allclose(after[term], before[term] * factors.get(term, 1.0))
    np.testing.assert_allclose(after["s_p"], sum(after[t] for t in TERM_NAMES))
    (term, _), = MUTATIONS[name].term_factors
    assert np.all(after["s_p"] < before["s_p"]) or not np.any(before[term] > 0)


def _plc_steps(parts) -> int:
    """The PLC path's DiscreteTimeDelay length in periods (its state buffers one value a step)."""
    delay = parts.diagram.GetSubsystemByName("plc_delay")
    return delay.CreateDefaultContext().get_discrete_state_vector().size()


def test_hidden_latency_lengthens_the_plc_path_by_the_delay(setup):
    period = setup.scenario.safety.control_period
    plain = _plc_steps(build_hrsf_screwing_diagram(setup, ORACLE))
    for name, extra in (("latency_plus_0.5s", 0.5), ("latency_plus_20pct", None)):
        mutated = _plc_steps(build_hrsf_screwing_diagram(setup, ORACLE,
                                                         mutation=MUTATIONS[name]))
        if extra is None:
            from hrsf_drake.diagrams.hrsf_screwing import method_preset
            extra = 0.2 * method_preset(ORACLE, setup.scenario).max_latency
        assert mutated - plain == round(extra / period)


def test_the_wiring_mutations_change_the_wiring(setup):
    swap = build_hrsf_screwing_diagram(setup, ORACLE, mutation=MUTATIONS["swap_hands_thighs"])
    assert swap.diagram.HasSubsystemNamed("mutation_region_swap")
    assert not build_hrsf_screwing_diagram(setup, ORACLE).diagram.HasSubsystemNamed(
        "mutation_region_swap")
    bypass = build_hrsf_screwing_diagram(setup, ORACLE, mutation=MUTATIONS["limiter_bypassed"])
    assert bypass.diagram.HasSubsystemNamed("bypass_full_speed")
    stale = build_hrsf_screwing_diagram(setup, ORACLE,
                                        mutation=MUTATIONS["stale_frames_accepted"])
    limiter = stale.systems["limiter"]
    context = limiter.CreateDefaultContext()
    old = PerceptionOutput("x", 0.0, 0.1, PerceptionStatus.NO_PERSON)
    limiter.GetInputPort("body_points").FixValue(context, old)
    limiter.GetInputPort("violation").FixValue(context, np.zeros(13))
    context.SetTime(100.0)  # a frame 100 s old is taken as current
    assert limiter.decide(context)[0] == limiter.full_speed
    plain_limiter = build_hrsf_screwing_diagram(setup, ORACLE).systems["limiter"]
    plain_context = plain_limiter.CreateDefaultContext()
    plain_limiter.GetInputPort("body_points").FixValue(plain_context, old)
    plain_limiter.GetInputPort("violation").FixValue(plain_context, np.zeros(13))
    plain_context.SetTime(100.0)
    assert plain_limiter.decide(plain_context)[0] == plain_limiter.most_restrictive


def test_swapping_regions_exchanges_hands_and_thighs_only():
    point = lambda region: BodyPoint(region, np.ones(3), 1.0, 1.0, 0.0)  # noqa: E731
    output = PerceptionOutput("x", 0.0, 0.1, PerceptionStatus.OK, (
        point(BodyRegion.HANDS), point(BodyRegion.THIGHS), point(BodyRegion.CHEST), point(None)))
    swapped = swap_regions(output, BodyRegion.HANDS, BodyRegion.THIGHS)
    assert [p.region for p in swapped.points] == [BodyRegion.THIGHS, BodyRegion.HANDS,
                                                  BodyRegion.CHEST, None]
    assert swap_regions(None, BodyRegion.HANDS, BodyRegion.THIGHS) is None


# The fast cases of the matrix: (base scenario, worker, mutation) that the judge flags, on the oracle
# with the smallest S_p margin; the unmutated system on the same episode shows zero.
FAST_CASES = [("blind_spot", "scripted", "no_person_clear", ORACLE.name, 0),
              # The 20-seed matrix's counterexample: body recognition's oracle error (p99 1.47 m)
              # puts the last point the camera sees of the worker stepping into the blind pocket
              # behind the robot 0.31 m outside the presence zone; the liberal exit margin
              # (v_h dt + Z_d) takes it as gone and the robot runs at full speed 0.99 m from them.
              ("blind_spot", "scripted", "liberal_exit", "oracle_body_recognition", 11),
              ("perception_stall", "walk_at_tool", "stale_frames_accepted", ORACLE.name, 0),
              ("default", "walk_at_tool", "limiter_bypassed", ORACLE.name, 0),
              ("default", "lunge_hand_first", "drop_s_h", ORACLE.name, 0)]


@pytest.mark.parametrize("scenario_name, worker, mutation, approach, seed", FAST_CASES)
def test_the_judge_flags_the_mutation_and_not_the_system(scenario_name, worker, mutation,
                                                         approach, seed):
    def judged(name):
        (row,) = run_episodes(EpisodeTask(approach, worker, name, (seed,), str(SCENARIOS),
                                          scenario_name))
        assert row["error"] is None, row["error"]
        return row["judge"]

    # The blind spot runs with the coverage check off (it warns): the presence logic must hold it.
    expect = pytest.warns(UserWarning) if scenario_name == "blind_spot" else contextlib.nullcontext()
    with expect:
        clean = judged(NO_MUTATION.name)
        broken = judged(mutation)
    assert clean["violations"] == 0, clean
    assert broken["violations"] > 0, broken
    assert broken["min_margin_m"] < 0
    # None: the robot was never faster than a close region allows (held slow throughout).
    assert clean["min_margin_m"] is None or clean["min_margin_m"] >= 0


def _slots(**changes):
    """Per-region z_dot_max, T_s and S_p as the episodes record them: the paper's speeds."""
    slots = {r.value: {"z": 0.05, "t_s": 0.19, "s_p": 2.3} for r in BodyRegion}
    for region in ("hands", "lower_arms", "upper_arms", "chest"):
        slots[region] = {"z": 0.1, "t_s": 0.18, "s_p": 2.29}
    slots["thighs"] = {"z": 0.2, "t_s": 0.16, "s_p": 2.25}
    for region, values in changes.items():
        slots[region] = {**slots[region], **values}
    return slots


def test_a_swap_is_bounded_by_the_lead_of_the_hand_over_the_lower_arm():
    a, b = MUTATIONS["swap_hands_thighs"].swapped_regions
    # Hands labelled thighs keep the thighs' 0.2 m/s until the lower arm (0.1 m/s) crosses S_p:
    # 0.19 m at 2.0 m/s, plus the longer braking 0.18 - 0.16 s; closing at 1.6 + 0.2 m/s; and the
    # hands are found 0.04 m later (S_p 2.29 against the thighs' 2.25).
    expected = 0.04 + (1.6 + 0.2) * (0.19 / 2.0 + 0.02)
    assert swap_size(_slots(), a, b) == pytest.approx(expected)
    # Thighs labelled hands: found later by S_p difference, at a lower cap (no time term).
    assert swap_size(_slots(thighs={"s_p": 3.0}), a, b) == pytest.approx(0.71)
    # A lower arm allowed faster than the hand does not end the hand's window: no bound.
    assert swap_size(_slots(lower_arms={"z": 0.2}), a, b) == math.inf
    # Labels of equal speed and S_p take nothing.
    assert swap_size(_slots(thighs={"z": 0.1, "t_s": 0.18, "s_p": 2.29}), a, b) == 0.0


def test_the_matrix_script_prints_a_verdict_per_mutation(tmp_path, capsys):
    mutations = load_sim("mutations")
    code = mutations.main(["--out", str(tmp_path), "--seeds", "1", "--jobs", "1",
                           "--approaches", ORACLE.name, "--workers", "walk_at_tool",
                           "--mutations", "limiter_bypassed", "--no_camera_scenarios",
                           "--no_progress"])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "| limiter_bypassed (the speed limiter bypassed (always full speed)) | flagged |" in text
    assert f"| {ORACLE.name} | 1 | 0 | 0 / 0 |" in text
    rows = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert len(rows) == 2
    # Rerunning resumes: nothing is simulated again.
    assert mutations.main(["--out", str(tmp_path), "--seeds", "1", "--jobs", "1",
                           "--approaches", ORACLE.name, "--workers", "walk_at_tool",
                           "--mutations", "limiter_bypassed", "--no_camera_scenarios",
                           "--no_progress"]) == 0
    assert len((tmp_path / "episodes.jsonl").read_text().splitlines()) == 2


def test_episode_fingerprints_round_trip_without_pickles(tmp_path):
    fingerprints = load_sim("episode_fingerprints")
    prints = {"a|w|0": {"judge": {"violations": 0, "min_margin_m": 0.5}, "monitor": {"x": 1},
                        "finished": False, "simulated_time": 2.0, "wall_time": 1.0,
                        "logs": {"cap": (np.arange(3.0), np.ones((2, 3)))}}}
    path = tmp_path / "prints.npz"
    fingerprints.save(str(path), prints)
    again = fingerprints.load(str(path))
    assert fingerprints.compare(again, again, 1e-9) == []
    changed = fingerprints.load(str(path))
    changed["a|w|0"]["logs"]["cap"][1][0, 0] = 1.5
    changed["a|w|0"]["judge"]["violations"] = 1
    problems = fingerprints.compare(again, changed, 1e-9)
    assert any("judge" in p for p in problems) and any("log cap differs" in p for p in problems)
