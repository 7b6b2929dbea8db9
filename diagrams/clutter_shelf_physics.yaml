# Grasping through clutter (thesis ch. 3): a juice bottle at the back of a bookshelf, behind a
# soda can, a pop-tart box and a salt shaker. The side walls and the back are immovable; the
# hand shoves the obstacles aside on its way in and grasps the bottle.
#   drake-push demo diagrams/clutter_shelf.yaml --html out/clutter_shelf.html
name: clutter_shelf_physics
description: The WAM reaches into a shelf, pushing the obstacles in front of the target aside, and grasps it.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: shelf, type: bookshelf, pose: {x: 0.95, y: 0.0, theta_deg: 0}}
objects:
  - {name: target, type: juice_bottle, pose: {x: 0.99, y: 0.02, theta_deg: 0}, support: shelf/shelf_1}
  - {name: can, type: soda_can, pose: {x: 0.87, y: 0.115, theta_deg: 0}, support: shelf/shelf_1}
  - {name: poptarts, type: poptart_box, pose: {x: 0.89, y: -0.095, theta_deg: 20}, support: shelf/shelf_1}
  - {name: shaker, type: salt_shaker, pose: {x: 0.83, y: 0.24, theta_deg: 0}, support: shelf/shelf_1}
  - {name: battery, type: battery_pack, pose: {x: 1.02, y: -0.20, theta_deg: 70}, support: shelf/shelf_1}
camera:
  config: {X_PB: {translation: [0.2, -0.9, 1.3]}}
  look_at: [0.95, 0.0, 0.85]
task:
  demo: clutter_grasp
  grasp_target: target
simulation: {object_mode: physics, plant: {time_step: 0.002}}
