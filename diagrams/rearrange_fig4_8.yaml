# Rearrangement under high uncertainty (thesis 4.3.3, Fig. 4.8): every object's pose is known
# only to a Gaussian with sigma_xy = 2 cm, sigma_theta = 0.05 rad (10 samples each). No static
# grasp encloses the can's uncertainty, so the pick-and-place planner finds no plan; the pushing
# planner sweeps the blockers out of the way and push-grasps the can, funnelling every sample
# into the hand (thesis: pushing succeeds, pick-and-place fails).
#   drake-push demo diagrams/rearrange_fig4_8.yaml --html out/rearrange_fig4_8.html
name: rearrange_fig4_8
description: Rearrange clutter and push-grasp the can under 2 cm / 0.05 rad pose uncertainty.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: can, type: soda_can, pose: {x: 0.90, y: 0.02, theta_deg: 0},
     uncertainty: {sigma_xy: 0.02, sigma_theta: 0.05, samples: 10}}
  - {name: bottle, type: juice_bottle, pose: {x: 0.74, y: 0.05, theta_deg: 0},
     uncertainty: {sigma_xy: 0.02, sigma_theta: 0.05, samples: 10}}
  - {name: poptarts, type: poptart_box, pose: {x: 0.72, y: -0.12, theta_deg: 15},
     uncertainty: {sigma_xy: 0.02, sigma_theta: 0.05, samples: 10}}
  - {name: shaker, type: salt_shaker, pose: {x: 0.95, y: 0.33, theta_deg: 0},
     uncertainty: {sigma_xy: 0.02, sigma_theta: 0.05, samples: 10}}
  - {name: battery, type: battery_pack, pose: {x: 0.96, y: -0.32, theta_deg: 60},
     uncertainty: {sigma_xy: 0.02, sigma_theta: 0.05, samples: 10}}
camera:
  config: {X_PB: {translation: [0.1, 0.0, 1.6], rotation: !Rpy {deg: [-135, 0, -90]}}}
task:
  rearrange: {goal_object: can, goal: in_hand, planner: pushing, goto: rrt}
