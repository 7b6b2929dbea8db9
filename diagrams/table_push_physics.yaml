# The foundation's demo: a cluttered table in front of the WAM; the hand
# pushes along a straight line toward the juice bottle (kinematic replay).
name: table_push_physics
description: The straight push of table_push in Drake's contact simulation (objects are free bodies).
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: target, type: juice_bottle, pose: {x: 0.80, y: 0.02, theta_deg: 0},
     uncertainty: {sigma_xy: 0.01, sigma_theta: 0.1, samples: 30}}
  - {name: can, type: soda_can, pose: {x: 0.72, y: 0.22, theta_deg: 0}}
  - {name: poptarts, type: poptart_box, pose: {x: 0.90, y: -0.16, theta_deg: 30}}
  - {name: big_box, type: large_box, pose: {x: 1.05, y: 0.28, theta_deg: -10}}
  - {name: dumbbell, type: dumbbell, pose: {x: 0.68, y: -0.30, theta_deg: 90}}
  - {name: shaker, type: salt_shaker, pose: {x: 0.98, y: 0.00, theta_deg: 0}}
camera:
  config: {X_PB: {translation: [0.95, -1.0, 1.45]}}
  look_at: [0.85, 0.0, 0.75]
task:
  push: {target: target, approach_deg: 0, distance: 0.20, standoff: 0.10, height: 0.06, speed: 0.1}
simulation: {object_mode: physics, plant: {time_step: 0.002}}
