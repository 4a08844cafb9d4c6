"""The command line `python -m hrsf_drake.ssm --explain --method M`: builds the method's Diagram in
the scenario and prints each S_p term with its formula and numbers (`ssm_terms.SsmTerms.lines`).
Above the builder, so that the terms module stays below it."""

from __future__ import annotations

import argparse

from hrsf_drake.config_loading import add_scenario_arguments, chosen_scenario_name
from hrsf_drake.diagrams import ssm_terms
from hrsf_drake.diagrams.approaches import all_method_names, parse_method
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.model_paths import models_dir
from hrsf_drake.scenario import load_scenario


def main(argv: list[str] | None = None) -> int:
    """`python -m hrsf_drake.ssm --explain --method M [--scenario_name N ...]`: builds the method's
    Diagram in the scenario and prints its terms' explanation."""
    parser = argparse.ArgumentParser(prog="python -m hrsf_drake.ssm", description=ssm_terms.__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--explain", action="store_true", required=True,
                        help="print each S_p term with its formula and numbers")
    parser.add_argument("--method", required=True, choices=all_method_names())
    parser.add_argument("--quick", action="store_true", help="the quick scenario")
    add_scenario_arguments(parser, default_file=models_dir().parent / "sims" / "scenarios.yaml",
                           default_name="default", quick_name="quick")
    args = parser.parse_args(argv)
    name = chosen_scenario_name(args)
    scenario = load_scenario(filename=args.scenario_file, scenario_name=name,
                             scenario_text=args.scenario_text)
    method = parse_method(args.method)
    parts = build_hrsf_screwing_diagram(prepare_study(scenario), method)
    terms = parts.systems.get("ssm_terms")
    if terms is None:
        parser.error(f"{method.name} has no S_p (only the perception methods do)")
    print(f"scenario {name!r} ({args.scenario_file})")
    print("\n".join(terms.lines))
    return 0
