# Where pick-and-place fails (thesis 4.3.2, Fig. 4.7): a soda can hidden behind a large box on
# a cabinet shelf. The box cannot be grasped or lifted and the cabinet's walls leave no way
# around it, so the pick-and-place planner finds no plan; the pushing planner sweeps the box
# aside along the shelf and push-grasps the can (thesis: planned in 51.2 s). The robot stands
# low (base at 0.45 m) so that the hand at push height above the shelf (0.5 m) reaches the can at
# 0.95 m; the shelf is just wide enough for the box beside the hand's way to the can.
#   drake-push demo diagrams/rearrange_fig4_7.yaml --html out/rearrange_fig4_7.html
name: rearrange_fig4_7
description: Sweep the large box aside on a cabinet shelf and push-grasp the can hidden behind it.
robot:
  base: {xyz: [0.0, 0.0, 0.45], rpy_deg: [0, 0, 0]}
furniture:
  - {name: cabinet, type: cabinet, pose: {x: 0.81, y: 0.0, theta_deg: 0}}
objects:
  - {name: can, type: soda_can, support: cabinet/shelf, pose: {x: 0.93, y: -0.17, theta_deg: 0}}
  - {name: box, type: large_box, support: cabinet/shelf, pose: {x: 0.745, y: 0.0, theta_deg: 0}}
camera:
  config: {X_PB: {translation: [0.0, 0.20, 1.05]}, focal: !FovDegrees {y: 55}}
  look_at: [0.81, 0.0, 0.58]
task:
  rearrange: {goal_object: can, goal: in_hand, planner: pushing, goto: rrt}
