# Named scenarios of the screwing study (sims/screwing.py --scenario_name NAME).
# Every field has a default in hrsf_drake/scenario.py; a scenario names only what it changes.

# The paper's screwing task with the defaults.
default: {}

# A shorter cycle for smoke tests: one screw, a short dwell.
quick:
  path:
    screws: [screw_2]
    dwell: 0.5
