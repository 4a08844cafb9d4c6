# The paper's own numbers that `sims/paper_tables.py` sets beside this project's measurements:
# Bricher and Mueller, "A body-part-aware human-robot safety framework", Sensors 2025, transcribed
# once from /work/shared/reference/hrsf_paper.tex (`source`: the table's LaTeX label and its lines).
#
# Numbers that hrsf_drake already holds are not written again here; the entry names where they are:
# t_Lat-Max and the error bounds in `hrsf_drake.perception.methods.PAPER_PRESETS`, the speeds of
# Table velocity_body in `hrsf_drake.speed_presets.PAPER_TABLE_MM_S`.
# Loaded with yaml.safe_load (`hrsf_drake.paper_tables.load_paper_reference`).

sep_distance:
  source: {label: tab:sep_distance, lines: [581, 596]}
  t_lat_max_ms: hrsf_drake.perception.methods.PAPER_PRESETS (max_latency)
  # S_h [mm] as printed (the paper's S_h = 1.6 m/s x t_Lat-Max).
  s_h_mm:
    body_recognition: 592
    pose_estimation: 488
    body_segmentation: 894
    body_part_segmentation: 1299

overall_prediction_error_estimation:
  source: {label: tab:overall_prediction_error_estimation, lines: [639, 653]}
  error_bound_mm: hrsf_drake.perception.methods.PAPER_PRESETS (error_bound)
  note: >-
    Upper bounds: the mean offsets plus standard deviations over all measurement conditions
    (line 634), restricted to measurements below 6 m from the camera (line 658).

velocity_body:
  source: {label: tab:velocity_body, lines: [826, 841]}
  z_dot_max_mm_s: hrsf_drake.speed_presets.PAPER_TABLE_MM_S

force_determination:
  source: {label: fig:force_determination, lines: [695, 822]}
  setup: >-
    A GTE CBSF-75 Basic force gauge; the robot stops when an external joint torque exceeds 20 Nm;
    five velocities, ten repeats each (line 693); the velocities are not named, the plots' axes and
    threshold lines run from 0 to 300 mm/s.
  cases:
    transient: "a) robot movement towards the operator (Force_mu_engine, lines 722-743)"
    quasi_static: "b) vertical robot movement, squeezing (Force_mu_top, lines 786-808)"
  measured_points: >-
    not in the .tex: the plotted means and standard deviations are read from Force_Levels.csv,
    which the paper's source does not include.
  # The dashed ISO/TS 15066 threshold lines drawn in both plots, with the caption's colours
  # (lines 726-731 and 738-743; the same in case b, lines 790-795 and 803-808; caption lines 819-820).
  force_thresholds_n:
    - {body_part: skull, colour: green, value: 130, regions: [skull_forehead]}
    - {body_part: lower legs, colour: orange, value: 130, regions: [lower_legs]}
    - {body_part: hands/fingers/lower arms, colour: red, value: 140, regions: [hands, lower_arms]}
    - {body_part: chest, colour: blue, value: 140, regions: [chest]}
    - {body_part: upper arms, colour: violet, value: 150, regions: [upper_arms]}
    - {body_part: upper legs, colour: black, value: 220, regions: [thighs]}
  pressure_thresholds_n_per_cm2:
    - {body_part: skull, colour: green, value: 110, regions: [skull_forehead]}
    - {body_part: chest, colour: blue, value: 120, regions: [chest]}
    - {body_part: hands/fingers/lower arms, colour: red, value: 180, regions: [hands, lower_arms]}
    - {body_part: upper arms, colour: violet, value: 190, regions: [upper_arms]}
    - {body_part: lower legs, colour: orange, value: 210, regions: [lower_legs]}
    - {body_part: upper legs, colour: black, value: 220, regions: [thighs]}

cycle:
  source: {label: tab:cycle, lines: [1028, 1044]}
  note: ten repetitions per method, measured on the robot controller (lines 1014 and 1019).
  # t_Cycle [s], mean and standard deviation, keyed by the perception method or the approach.
  t_cycle_s:
    body_recognition: {title: Human Body Recognition, mean: 24.84, std: 2.31}
    body_segmentation: {title: Human Body Segmentation, mean: 25.60, std: 0.41}
    pose_estimation: {title: Human Pose Estimation, mean: 22.81, std: 1.17}
    body_part_segmentation: {title: Human Body Part Segmentation, mean: 22.78, std: 0.37}
    laser_scanner: {title: Laser Scanner, mean: 26.98, std: 0.59}
    no_safety: {title: No Additional Safety System, mean: 35.08, std: 0.04}

# The appendix: its tables have captions and labels but empty bodies in the .tex (the numbers are
# not in the source), so they are listed without values. Two labels appear twice (lines 1080-1109
# and 1112-1137, the same captions).
appendix:
  standing_poses_body_related:
    source: {label: tab:standing_poses_body_related, lines: [1080, 1089]}
    caption: standing poses (top) and sitting poses (bottom) by distance to the camera, human-body-related methods
    methods: [body_recognition, body_segmentation]
    postures: [standing, sitting]
  dynamic_poses_body_related:
    source: {label: tab:dynamic_poses_body_related, lines: [1092, 1099]}
    caption: dynamic movements (left to right at varying distances, gesticulation with hands/arms, box lifting), human-body-related methods
    methods: [body_recognition, body_segmentation]
    postures: [dynamic]
  standing_poses_body_part_related:
    source: {label: tab:standing_poses_body_part_related, lines: [1140, 1147]}
    caption: standing poses by separation distance and body part, human-body-part-related methods
    methods: [pose_estimation, body_part_segmentation]
    postures: [standing]
  sitting_poses_body_part_related:
    source: {label: tab:sitting_poses_body_part_related, lines: [1102, 1109]}
    caption: sitting poses by distance and body part, human-body-part-related methods
    methods: [pose_estimation, body_part_segmentation]
    postures: [sitting]
  dynamic_poses_body_part_related:
    source: {label: tab:dynamic_poses_body_part_related, lines: [1151, 1159]}
    caption: poses at dynamic movement, human-body-part-related methods
    methods: [pose_estimation, body_part_segmentation]
    postures: [dynamic]
