# Named scenarios of the screwing study (sims/screwing.py --scenario_name NAME).
# Every field has a default in hrsf_drake/scenario.py; a scenario names only what it changes.

# The paper's screwing task with the defaults: three screws, the worker walks in (coexistence),
# works at the engine block (collaboration) and leaves for another spot (cooperation).
default: {}

# The paper's assumptions: S_p without the robot's braking time (T_s = 0). The laser scanner's S
# shrinks with it (1.36 m instead of 1.67 m), and its field around the task's restricted space
# (0.73 m) would leave a corridor along the right fence by which a worker reaches its S_p unseen
# (the coverage check refuses it: (-0.55, -1.55) m); a restricted space of 0.9 m closes it.
paper:
  safety:
    stopping_time: 0.0
  cell:
    restricted_space_radius: 0.9

# The paper's experiment, calibrated (issue "Paper"): the path and the worker's timing chosen so that
# the two baselines match the paper's Table "cycle" (no safety 35.08 s, laser scanner 26.98 s),
# and the three phases of its Figure "best_results": full speed while the worker walks in, reduced
# while the worker is at the engine block, faster again when the worker works elsewhere.
# - the path: home close above the block (the robot's point speeds, which the cap bounds, are
#   smaller there), approach points 5 cm above the screws, and a dwell of 3.27 s per screw, so that
#   the whole cycle at the most restrictive speed (no safety) takes the paper's 35.08 s;
# - the worker: at the block for 18.75 to 19.75 s, so that the laser scanner's cycle takes the
#   paper's 26.98 s; then at a spot 3.6 m from the base, outside the scanner's field and every
#   approach's S_p (the paper's cooperation phase, where the robot speeds up again).
# The HRSF rows are then predictions with the paper's latencies, errors and speed table inside this
# project's S_p (sims/screwing.py --scenario_name paper_cell --repetitions 10).
paper_cell:
  path:
    home: [-0.3, 0.55, 0.3, -0.9, -0.2, 1.6, 0.0]
    approach_height: 0.05
    dwell: 3.27
  human:
    walking_speed: [1.1, 1.3]
    collaboration_time: [18.75, 19.75]
    cooperation_spot: [3.3, 1.5]

# Directed S_r and S_s (beyond the paper): the robot's travel towards each body point, bounded from
# its path (hrsf_drake/directed_reach.py), instead of its largest point speed in every direction.
# The adversarial workers' base for it: python sims/mutations.py --baseline_only --scenario_name
# directed_speeds; the study: sims/screwing.py --scenario_name paper_cell --scenario_text
# "{safety: {directed_speeds: true}}".
directed_speeds:
  safety:
    directed_speeds: true

# The ISO/TS 15066 formula speeds for the authored iiwa instead of the paper's measured table.
iso_speeds:
  safety:
    speed_preset: iso

# The same cell and task with a Universal Robots UR5e (models/ur5e/, the registry entry in
# hrsf_drake/robots.py) on the iiwa's base frame: its home pose (beside the engine block, tool down)
# and the three screws are within its 850 mm reach. The speed caps are the ISO/TS 15066 formula
# speeds from the UR5e's own masses: the paper's table was measured on the iiwa.
#   python sims/screwing.py --scenario_name ur5e --quick
ur5e:
  robot:
    model: ur5e
  safety:
    speed_preset: iso

# A worker who sits at the engine block.
sitting:
  human:
    sitting_probability: 1.0

# A short cycle for smoke tests (sims/screwing.py --quick): one screw, a short dwell, a worker who
# starts near and stays briefly.
quick:
  path:
    home: [-0.3, 0.55, 0.3, -0.9, -0.2, 1.6, 0.0]
    screws: [screw_2]
    dwell: 1.0
  human:
    start: [3.2, -0.4]
    start_delay: [0.0, 0.2]
    collaboration_time: [3.0, 4.0]
  simulation:
    max_time: 60.0

# The oracles with this project's own perception: Z_d and t_Lat-Max of the trained networks
# (models/perception/measured_presets.json, from sims/perception_accuracy.py and
# sims/perception_latency.py) instead of the paper's tables.
measured:
  perception:
    presets: measured

# What faster perception would buy: every method's latency at a fifth of the paper's.
fast_perception:
  perception:
    latency_scale: 0.2

# Contact in the loop: the compliant, PD-driven worker in the robot's plant (its regions with the
# stiffness of ISO/TS 15066 Table A.3), starting next to the engine block and reaching into the
# robot's path, so that contacts happen and their forces and pressures are measured; the robot is
# position-stiff (as in the contact study) and has its 20 Nm collision stop, which ends the cycle.
# The measured forces include the worker's own push (its actuators) and the robot's motion when it
# is pushed, which the safety monitor counts too. Slower to run.
# python sims/screwing.py --scenario_name contact --methods oracle_body_part_segmentation no_safety safety_off
contact:
  robot:
    kp: 4000.0
    kd: 126.5
  human:
    physical: true
    start: [1.7, 0.4]
    start_jitter: 0.1
    start_delay: [0.0, 0.5]
    work_spot: [1.16, 0.0]
    work_jitter: 0.02
  path:
    dwell: 1.0
  simulation:
    max_time: 40.0

# The clamp: the worker leans over the engine block and rests the right hand, back up, on screw 1,
# where the robot's tool comes down; the hand touches the block (human.physical_hand_supports), so
# the tool pins it against the block (ISO/TS 15066's quasi-static contact). With the `contact`
# scenario it is the contact table's second worker (README "Contacts in the loop").
# python sims/screwing.py --scenario_name contact_clamp --methods oracle_body_part_segmentation no_safety
contact_clamp:
  robot:
    kp: 4000.0
    kd: 126.5
  human:
    physical: true
    physical_hand_supports: [engine_block]
    adversary:
      kind: approach
      start: [1.5, -0.5]
      start_jitter: 0.05
      target: [1.2, -0.4]
      target_jitter: 0.02
      start_delay: [0.0, 0.0]
      speed: 0.5
      action: rest_hand
      hand_point: [0.55, -0.15, 1.12]
      action_time: [15.0, 15.0]
      duration: 15.0
  simulation:
    max_time: 15.0

# The issue's blind spot: the worker works behind the robot, where the camera cannot see him and the
# fences of the default cell leave a pocket. The coverage check refuses it (every approach); with the
# check switched off it shows the presence logic: the camera approaches see the worker walk in and
# lose him behind the robot, and hold the restrictive speed (PERSON_LOST). `sims/mutations.py` runs it
# for the camera approaches (the laser scanner has no presence logic: refused there).
blind_spot:
  path:
    home: [-0.3, 0.55, 0.3, -0.9, -0.2, 1.6, 0.0]
    screws: [screw_2]
    dwell: 1.0
  human:
    start: [3.2, -0.4]
    start_delay: [0.0, 0.2]
    collaboration_time: [3.0, 4.0]
    work_spot: [-0.75, -0.55]
    cooperation_spot: [-0.75, -0.55]
  cell:
    enforce_coverage: false
  simulation:
    max_time: 60.0

# A fault for the limiter's age check: the camera (or the network) hangs from 0.5 s to 6 s, while
# `sims/mutations.py` sends the `walk_at_tool` worker at the tool: the last frame, taken when the
# worker was still far away, grows stale, and the limiter must hold the restrictive speed until
# frames come again (the mutation "stale frames accepted" is the defect that would not).
#   python sims/screwing.py --scenario_name perception_stall --worker walk_at_tool
perception_stall:
  perception:
    stall: [0.5, 6.0]
