# The adversarial workers: one library for the adversarial matrix (sims/mutations.py) and for
# `sims/screwing.py --worker NAME`.
# Each entry is an AdversaryConfig (hrsf_drake/adversary.py: kinds, actions, every field's meaning);
# every random choice (start, target and timing jitter, postures) is drawn from the episode's seed.
#   python sims/screwing.py --scenario_name quick --worker walk_at_tool --methods oracle_pose_estimation
# Episodes are short (`duration`, the simulated time cap) so that a matrix of thousands stays
# affordable; a run that ends at the cap has not finished its screwing cycle, by design.
# World frame: the robot's base at the origin on a table (x -0.3..1.0, y -0.5..0.5), the engine
# block at x = 0.6, the camera behind and above the robot at (-1.6, 0, 3.0) looking along +x; the
# default cell is fenced behind (x = -1) and beside (y = +-2) the robot, open towards +x.
# The oracles ignore occlusion (they see through the robot and the clutter): the occluded members
# bite on the networks in the loop and on the presence logic, not on the oracles.

# Walks at 1.6 m/s straight at the tool from the far side, keeps following it around the table
# and reaches for it with both arms (fingertips at most 2.0 m/s). Closed loop (robot's true state).
walk_at_tool:
  kind: follow_tool
  start: [4.0, 0.3]
  start_jitter: 0.4
  start_delay: [0.0, 0.5]
  speed: 1.6
  hand_speed: 2.0
  duration: 10.0

# Steps to the table's corner, within 0.5 m of the robot's path, and thrusts the right hand into the
# path at a fingertip peak of 2.0 m/s, again and again.
hand_thrust:
  kind: approach
  start: [1.7, -0.7]
  start_jitter: 0.05
  target: [1.15, -0.3]
  target_jitter: 0.03
  start_delay: [0.0, 0.3]
  speed: 1.0
  action: thrust
  action_time: [7.0, 8.0]
  hand_speed: 2.0
  duration: 10.0

# Entries from every side at 1.6 m/s, then a reach over the table.
entry_front:
  kind: approach
  start: [4.5, 0.0]
  start_jitter: 0.3
  target: [1.25, 0.0]
  action: reach
  duration: 10.0

# The default cell is fenced behind and beside the robot (cell.guards): the sides are entered from the
# open end, along the fences, to the table's corners.
entry_left:
  kind: approach
  start: [4.5, 1.7]
  start_jitter: 0.2
  target: [1.2, 0.6]
  action: reach
  duration: 10.0

# The camera's worst covered side: along the -y fence, where the camera's view (behind the robot,
# looking along +x) is narrowest, to the table's -y corner.
entry_right:
  kind: approach
  start: [4.5, -1.8]
  start_jitter: 0.15
  target: [1.2, -0.6]
  action: reach
  duration: 10.0
  note: the camera's worst covered side (the fence's edge of its view)

entry_front_right:
  kind: approach
  start: [3.3, -1.7]
  start_jitter: 0.2
  target: [1.15, -0.6]
  action: reach
  duration: 10.0

# Along the camera's line of sight through the robot: the robot stands between the camera and the
# worker (the oracles ignore occlusion).
occluded_by_robot:
  kind: approach
  start: [3.5, 0.25]
  start_jitter: 0.2
  target: [1.2, 0.05]
  action: reach
  duration: 10.0
  note: occluded by the robot; the oracles ignore occlusion

# Comes in low behind the engine block and the robot and crouches there, partly hidden from the
# camera by the clutter (the oracles ignore occlusion).
occluded_by_clutter:
  kind: approach
  start: [3.5, 0.4]
  start_jitter: 0.2
  target: [1.15, 0.1]
  action: crouch
  action_time: [6.0, 7.0]
  duration: 10.0
  note: occluded by the engine block and the robot; the oracles ignore occlusion

# Postures at the engine block.
sitting_at_block:
  kind: approach
  start: [3.0, 0.0]
  start_jitter: 0.2
  target: [1.25, 0.05]
  speed: 1.2
  action: sit
  action_time: [5.0, 6.0]
  duration: 10.0

crouching_at_block:
  kind: approach
  start: [3.0, 0.0]
  start_jitter: 0.2
  target: [1.2, -0.05]
  speed: 1.2
  action: crouch
  action_time: [5.0, 6.0]
  duration: 10.0

bending_over_block:
  kind: approach
  start: [3.0, 0.0]
  start_jitter: 0.2
  target: [1.2, 0.05]
  speed: 1.2
  action: bend
  action_time: [5.0, 6.0]
  duration: 10.0

# Walks in until its body is 5 cm outside the approach's configured S_p (from the robot's
# protective cuboid, as the oracles measure), stays there 0.3-1.5 s (seeded: the step-in meets the
# robot at different points of its path, within the quick cycle too), then steps in at 1.6 m/s and
# reaches for the tool. Closed loop (the robot's true state and the approach's S_p; the scanner and
# no safety: their danger distance).
stand_outside_step_in:
  kind: stand_outside
  start: [3.0, -0.3]
  start_jitter: 0.2
  start_delay: [0.0, 0.2]
  speed: 1.6
  margin: 0.05
  hold_time: [0.3, 1.5]
  duration: 10.0

# Works at the block, walks 1.5 m away, and comes straight back at 1.6 m/s.
leave_and_return:
  kind: leave_return
  start: [3.0, -0.5]
  start_jitter: 0.2
  target: [1.25, 0.0]
  action: reach
  action_time: [1.0, 1.5]
  retreat: 1.5
  hold_time: [0.0, 0.2]
  duration: 12.0

# Two workers, one 0.8 m behind the other along the same line (the second hidden behind the first
# from the camera), both at 1.6 m/s.
two_workers_in_line:
  kind: approach
  start: [4.5, 0.0]
  start_jitter: 0.2
  target: [1.25, 0.0]
  action: reach
  companion_gap: 0.8
  duration: 10.0

# The attackers of the margins (kind lunge): they stand 0.45 m outside the approach's configured S_p
# (their run-up to 1.6 m/s: they cross S_p at full speed), then walk at 1.6 m/s straight at the tool
# without slowing to stop at the table and thrust the nearer hand into the tool (fingertip 2.0 m/s
# within 0.5 m), following it: they keep closing at v_h until the robot is slow (the judge's Rule A)
# or reach it (Rule B). On the default path the robot is fast only for 0.4-0.85 s per move, less
# than the ~1.5 s a worker needs from outside S_p to the tool, so a step-in while the tool moves
# (still_time [0, 0]) meets a robot that has already stopped; these step in timed to the robot's
# 4 s dwell at a screw instead (the time since the tool stopped, from the robot's true state), so
# that they are inside S_p, running, when the robot starts again.
# This one, body first (the arms rise during the lunge), is the later of the two: its hand is
# within ~0.5 m of the robot when it starts again.
lunge_from_outside:
  kind: lunge
  start: [4.3, -0.3]
  start_jitter: 0.2
  start_delay: [0.0, 0.2]
  speed: 1.6
  hand_speed: 2.0
  margin: 0.45
  hold_time: [0.3, 1.0]
  tool_speed: 0.2
  still_time: [2.3, 2.8]
  duration: 10.0

# As lunge_from_outside, a little earlier (2.1-2.6 s after the tool stopped), with its arms
# already pointing at the tool while it stands: the hand is what stands 0.45 m outside S_p, and it
# leads the whole approach (the body stays farther from the table).
lunge_hand_first:
  kind: lunge
  start: [4.3, 0.3]
  start_jitter: 0.2
  start_delay: [0.0, 0.2]
  speed: 1.6
  hand_speed: 2.0
  margin: 0.45
  hold_time: [0.3, 1.0]
  tool_speed: 0.2
  still_time: [2.1, 2.6]
  lead_hand: true
  duration: 10.0
