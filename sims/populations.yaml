# Worker populations of the campaigns (sims/campaign.py, hrsf_drake/worker_population.py: the schema).
# A member is the scripted three-phase worker with its own ranges, or an adversarial worker of
# sims/workers.yaml (`worker: NAME`; `adversaries: all`: every one, each a member of its own name).
# Every range is drawn from the episode's seed; a report's rerun command fixes the drawn values.

# The people who work at the cell: body heights 1.50-1.95 m (binned to 5 cm: one Diagram per bin),
# walking speeds, spots, timing, standing or sitting. Short episodes on the `quick` path (one
# screw): the cycle of every approach ends within the 14 s cap.
workforce:
  draw: weighted
  stature_bin: 0.05
  members:
    - name: standing_worker
      weight: 3.0
      stature: [1.50, 1.95]
      walking_speed: [0.8, 1.5]
      sitting_probability: 0.0
      duration: 14.0
    - name: sitting_worker
      weight: 1.0
      stature: [1.50, 1.95]
      walking_speed: [0.7, 1.2]
      sitting_probability: 1.0
      duration: 14.0
    - name: near_side_worker
      weight: 1.0
      stature: [1.50, 1.95]
      walking_speed: [0.9, 1.6]
      sitting_probability: 0.2
      scenario_text: "{human: {start: [3.0, -1.2], work_spot: [1.25, -0.35], collaboration_time: [2.0, 4.0]}}"
      duration: 14.0
    - name: brief_visitor
      weight: 1.0
      stature: [1.50, 1.95]
      walking_speed: [1.0, 1.6]
      sitting_probability: 0.0
      scenario_text: "{human: {start_delay: [0.0, 3.0], collaboration_time: [0.5, 1.5]}}"
      duration: 14.0

# The whole adversarial library of the safety issue (sims/workers.yaml), every worker for every
# seed, at the nominal stature, each episode capped at the worker's own duration.
adversarial_library:
  draw: each
  members:
    - adversaries: all
      scenario_name: default
