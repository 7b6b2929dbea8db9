# Pushing vs. pick-and-place (thesis 4.3.2, Fig. 4.6): retrieve the soda can from among the
# clutter. A large box blocks the straight way to the can; small graspable objects (a juice
# bottle, a pop-tart box, a salt shaker, a battery pack) crowd the ways around it. The pushing
# planner sweeps the large box aside and push-grasps the can (one object moved); the
# pick-and-place planner cannot grasp the box, so it must pick up and place two of the small
# objects to reach the can around the box: a longer plan, longer to plan and to execute
# (thesis: both planners succeed, pick-and-place with more actions). Set planner:
# pick_and_place to compare.
#   drake-push demo diagrams/rearrange_fig4_6.yaml --html out/rearrange_fig4_6.html
name: rearrange_fig4_6
description: Retrieve the can from clutter; pushing sweeps the large box, pick-and-place lifts two blockers.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: can, type: soda_can, pose: {x: 0.90, y: 0.0, theta_deg: 0}}
  - {name: box, type: large_box, pose: {x: 0.70, y: 0.0, theta_deg: 0}}
  - {name: bottle, type: juice_bottle, pose: {x: 0.87, y: -0.14, theta_deg: 0}}
  - {name: poptarts, type: poptart_box, pose: {x: 0.76, y: -0.22, theta_deg: 30}}
  - {name: shaker, type: salt_shaker, pose: {x: 0.86, y: 0.13, theta_deg: 0}}
  - {name: battery, type: battery_pack, pose: {x: 0.76, y: 0.21, theta_deg: -30}}
camera:
  config: {X_PB: {translation: [0.1, 0.0, 1.6], rotation: !Rpy {deg: [-135, 0, -90]}}}
task:
  rearrange: {goal_object: can, goal: in_hand, planner: pushing, goto: rrt}
