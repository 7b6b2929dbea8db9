# Object search in a cabinet (after thesis Table 5.1): a battery pack hides on
# the cabinet's shelf behind cans and boxes. `drake-push demo
# diagrams/search_cabinet.yaml --html out/search_cabinet.html`: the WAM removes
# objects in the CC-planned order, setting each on the side table, until the
# camera sees the battery pack whole.
name: search_cabinet
description: Find the battery pack hidden behind clutter on a cabinet shelf.
robot:
  base: {xyz: [0.0, 0.0, 0.50], rpy_deg: [0, 0, 0]}
furniture:
  - {name: cabinet, type: cabinet, pose: {x: 0.95, y: 0.0, theta_deg: 0}}
  - {name: side_table, type: table, pose: {x: 0.25, y: -0.88, theta_deg: 90}}
objects:
  - {name: battery, type: battery_pack, support: cabinet/shelf, pose: {x: 1.06, y: -0.04, theta_deg: 0}}
  - {name: can_a, type: soda_can, support: cabinet/shelf, pose: {x: 0.80, y: -0.02, theta_deg: 0}}
  - {name: box_a, type: poptart_box, support: cabinet/shelf, pose: {x: 0.92, y: -0.01, theta_deg: 0}}
  - {name: bottle_a, type: juice_bottle, support: cabinet/shelf, pose: {x: 0.82, y: 0.18, theta_deg: 0}}
  - {name: can_b, type: soda_can, support: cabinet/shelf, pose: {x: 0.84, y: -0.24, theta_deg: 0}}
camera:
  config: {X_PB: {translation: [0.0, 0.20, 1.05]}, focal: !FovDegrees {y: 55}}
  look_at: [0.95, 0.0, 0.58]
task:
  demo: search
  search_target: battery
