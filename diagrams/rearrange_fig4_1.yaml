# Rearrangement planning (thesis ch. 4, Fig. 4.1-4.4): the robot must pick up the soda can,
# which stands behind a large box (too wide to grasp, too heavy to lift). A dumbbell (too heavy
# to lift) stands right beside the box on the left and a low immovable wall on the right, so the
# box cannot be swept aside until the dumbbell is out of the way. The thesis' plan, planned
# backwards and executed forwards: sweep the dumbbell away to the left, sweep the box into the
# freed space, push-grasp the can.
#   drake-push demo diagrams/rearrange_fig4_1.yaml --html out/rearrange_fig4_1.html
# The dumbbell stands 68 cm out: its sweep, 27 cm along 28 deg, is then within the WAM's reach
# (at 70 cm it needed 26-27.5 cm along 27 deg, where the wrist is beyond the elbow's range).
name: rearrange_fig4_1
description: Sweep the dumbbell away, sweep the large box into the freed space, then push-grasp the can.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: can, type: soda_can, pose: {x: 0.93, y: 0.0, theta_deg: 0}}
  - {name: box, type: large_box, pose: {x: 0.70, y: 0.0, theta_deg: 0}}
  - {name: dumbbell, type: dumbbell, pose: {x: 0.68, y: 0.36, theta_deg: 90}}
obstacles:
  # a low wall on the table 27 cm to the right of the box: room for the sweeping hand, not for the box
  - {name: wall, size: [0.50, 0.04, 0.30], center: [0.80, -0.44, 0.88]}
camera:
  config: {X_PB: {translation: [0.1, 0.0, 1.6], rotation: !Rpy {deg: [-135, 0, -90]}}}
task:
  rearrange: {goal_object: can, goal: in_hand, planner: pushing, goto: rrt}
