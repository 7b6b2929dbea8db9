# Pushing vs. pick-and-place (thesis 4.3.2, Fig. 4.6): retrieve the soda can from among the
# clutter. A large box stands in front of the can, a little to one side; a juice bottle and a
# pop-tart box crowd the other way around it. The pushing planner sweeps the box and the pop-tart
# box aside, picks up the bottle (a push-grasp, then a placement) and push-grasps the can. The
# thesis' pick-and-place planner reached the can around the box after moving more objects; ours
# finds no static grasp of the can around the box and cannot lift the box, so it fails here (the
# closing of the README's rearrangement section has the measured difference). Set planner:
# pick_and_place to compare.
#   drake-push demo diagrams/rearrange_fig4_6.yaml --html out/rearrange_fig4_6.html
name: rearrange_fig4_6
description: Retrieve the can from clutter; pushing sweeps the large box and the pop-tarts and picks up the bottle.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: can, type: soda_can, pose: {x: 0.90, y: 0.0, theta_deg: 0}}
  - {name: box, type: large_box, pose: {x: 0.70, y: 0.12, theta_deg: 0}}
  - {name: bottle, type: juice_bottle, pose: {x: 0.87, y: -0.14, theta_deg: 0}}
  - {name: poptarts, type: poptart_box, pose: {x: 0.76, y: -0.22, theta_deg: 30}}
  - {name: shaker, type: salt_shaker, pose: {x: 0.95, y: 0.16, theta_deg: 0}}
  - {name: battery, type: battery_pack, pose: {x: 0.98, y: 0.30, theta_deg: -30}}
camera:
  config: {X_PB: {translation: [0.1, 0.0, 1.6], rotation: !Rpy {deg: [-135, 0, -90]}}}
task:
  rearrange: {goal_object: can, goal: in_hand, planner: pushing, goto: rrt}
