# Campaigns (sims/campaign.py --name NAME; schema: hrsf_drake/campaign_spec.py). A campaign is the
# grid approach x variant (x sweeps) x worker drawn from a population (sims/populations.yaml) x seed.
# File names are relative to this file.

# A short check (sims/campaign.py --quick): three approaches, two drawn workers and two adversarial
# ones, a few simulated seconds each.
quick:
  approaches: [oracle_body_part_segmentation, laser_scanner, no_safety]
  scenario_name: quick
  max_time: 3.0
  episodes_per_task: 2
  populations:
    - population: workforce
      seeds: 2
    - population: adversarial_library
      seeds: 1

# The safety campaign: every approach (the four oracles, the laser scanner, no safety) x (the whole
# adversarial library of sims/workers.yaml, 16 workers x 8 seeds, each capped at its own duration
# of 10-12 s, + the workforce population, 72 seeds, 14 s episodes on the one-screw path)
# = 6 x (128 + 72) = 1,200 episodes.
safety_1200:
  approaches: [oracle_body_part_segmentation, oracle_body_recognition, oracle_pose_estimation,
               oracle_body_segmentation, laser_scanner, no_safety]
  scenario_name: default
  # A task builds its Diagram once (about 1 s) for all of its episodes: one task per adversarial
  # worker and approach (its 8 seeds); a fresh process after 3 tasks (pydrake's leaked Diagrams).
  episodes_per_task: 8
  max_tasks_per_worker: 3
  populations:
    - population: adversarial_library
      seeds: 8
    - population: workforce
      seeds: 72
      scenario_name: quick

# Where body-part awareness pays: the saving against the laser scanner over the perception latency
# and the worker's distance from the robot (the work spot's x), 3 x 3 points, 10 workers each.
awareness_map:
  approaches: [oracle_body_part_segmentation, oracle_pose_estimation, laser_scanner]
  scenario_name: quick
  episodes_per_task: 5
  sweeps:
    - perception.latency_scale=0.2,0.5,1.0
    - "human.work_spot=[1.3, 0.05],[1.6, 0.05],[1.9, 0.05]"
  populations:
    - population: workforce
      seeds: 10
