# Rearrangement interleaved with feedback (thesis ch. 7, Attempt 3, Fig. 7.1): the robot must
# pick up the soda can G; the large box A (too wide to grasp, too heavy to lift, its pose known to
# 2 cm and 0.05 rad) stands in the can's negative goal region, and the dumbbell B stands beside
# A on the left. Swept to the right, A leaves the NGR only for some of its pose samples and
# pushing-model cases (about 60%); swept to the left it leaves for all of them but runs into B.
# The conservative planner (P = 1) therefore moves B first; the feedback planner (P = 0.5)
# sweeps A to the right, looks (the scenario camera's label and depth images), and plans again
# from what it saw, moving B only if A did not leave.
#   drake-push demo diagrams/feedback_fig7_1.yaml --html out/feedback_fig7_1.html
name: feedback_fig7_1
description: Sweep A aside with probability P of clearing the can's NGR, look, replan; move B only if needed.
robot:
  base: {xyz: [0.10, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: can, type: soda_can, pose: {x: 1.08, y: -0.20, theta_deg: 0}}
  - {name: A, type: large_box, pose: {x: 0.80, y: -0.20, theta_deg: 0},
     uncertainty: {sigma_xy: 0.02, sigma_theta: 0.05, samples: 10}}
  - {name: B, type: juice_bottle, pose: {x: 0.80, y: 0.30, theta_deg: 0}}
camera:
  config: {X_PB: {translation: [0.35, 0.0, 2.0]}}
  look_at: [0.85, 0.0, 0.73]
task:
  demo: feedback_rearrangement
  rearrange: {goal_object: can, goal: in_hand, planner: pushing, goto: rrt}
