# Object search on a bookshelf (after thesis Table 5.1): a salt shaker hides on
# the middle shelf behind bottles, cans and a pop-tart box. `drake-push demo
# diagrams/search_shelf.yaml --html out/search_shelf.html`: the WAM removes objects
# in the CC-planned order, setting each on the side table, until the camera sees
# the shaker whole.
name: search_shelf
description: Find the salt shaker hidden behind clutter on a bookshelf.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: shelf, type: bookshelf, pose: {x: 0.90, y: 0.0, theta_deg: 0}}
  - {name: side_table, type: table, pose: {x: 0.25, y: -0.88, theta_deg: 90}}
objects:
  - {name: shaker, type: salt_shaker, support: shelf/shelf_1, pose: {x: 1.02, y: 0.05, theta_deg: 0}}
  - {name: bottle_a, type: juice_bottle, support: shelf/shelf_1, pose: {x: 0.82, y: 0.08, theta_deg: 0}}
  - {name: can_a, type: soda_can, support: shelf/shelf_1, pose: {x: 0.93, y: 0.04, theta_deg: 0}}
  - {name: bottle_b, type: juice_bottle, support: shelf/shelf_1, pose: {x: 0.84, y: -0.12, theta_deg: 0}}
  - {name: poptarts, type: poptart_box, support: shelf/shelf_1, pose: {x: 0.80, y: 0.28, theta_deg: 10}}
  - {name: can_b, type: soda_can, support: shelf/shelf_1, pose: {x: 0.98, y: -0.28, theta_deg: 0}}
camera:
  config: {X_PB: {translation: [0.0, 0.25, 1.30]}, focal: !FovDegrees {y: 55}}
  look_at: [0.92, 0.0, 0.88]
task:
  demo: search
  search_target: shaker
