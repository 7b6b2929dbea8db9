# Object search in a fridge (after thesis Table 5.1): a salt shaker hides at the
# back of a fridge shelf; a soda can stands unseen right behind a juice bottle, so
# removing the bottle reveals it and the plan is made again (thesis 5.7).
# `drake-push demo diagrams/search_fridge.yaml --html out/search_fridge.html`.
name: search_fridge
description: Find the salt shaker at the back of a fridge shelf; a hidden can forces a replan.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: fridge, type: fridge_shelf, pose: {x: 0.98, y: 0.0, theta_deg: 0}}
  - {name: side_table, type: table, pose: {x: 0.25, y: -0.88, theta_deg: 90}}
objects:
  - {name: shaker, type: salt_shaker, support: fridge/shelf, pose: {x: 1.10, y: -0.03, theta_deg: 0}}
  - {name: bottle_a, type: juice_bottle, support: fridge/shelf, pose: {x: 0.83, y: 0.0, theta_deg: 0}}
  - {name: can_hidden, type: soda_can, support: fridge/shelf, pose: {x: 0.91, y: -0.015, theta_deg: 0}}
  - {name: bottle_b, type: juice_bottle, support: fridge/shelf, pose: {x: 0.85, y: -0.18, theta_deg: 0}}
  - {name: box_a, type: poptart_box, support: fridge/shelf, pose: {x: 0.83, y: 0.18, theta_deg: 0}}
camera:
  config: {X_PB: {translation: [0.0, 0.15, 1.30]}, focal: !FovDegrees {y: 55}}
  look_at: [0.98, 0.0, 0.90]
task:
  demo: search
  search_target: shaker
