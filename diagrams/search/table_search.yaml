# Object search on a table (thesis ch. 5): a salt shaker hides behind clutter;
# `drake-push search scene diagrams/search/table_search.yaml --run` plans which
# objects to remove and carries the plan out until the shaker is fully visible;
# `--html out/table_search.html` also executes it in the diagram, the WAM setting
# each removed object on the side table (out of the camera's view).
name: table_search
description: Find the salt shaker hidden among boxes and bottles on a table.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
  - {name: side_table, type: table, pose: {x: 0.25, y: -0.88, theta_deg: 90}}
objects:
  - {name: shaker, type: salt_shaker, pose: {x: 1.02, y: 0.05, theta_deg: 0}}
  - {name: box_a, type: poptart_box, pose: {x: 0.80, y: 0.05, theta_deg: 90}}
  - {name: box_b, type: poptart_box, pose: {x: 0.85, y: -0.40, theta_deg: 20}}
  - {name: bottle_a, type: juice_bottle, pose: {x: 0.62, y: 0.35, theta_deg: 0}}
  - {name: bottle_b, type: juice_bottle, pose: {x: 1.08, y: -0.10, theta_deg: 0}}
  - {name: can, type: soda_can, pose: {x: 1.00, y: 0.45, theta_deg: 0}}
  - {name: poptarts, type: poptart_box, pose: {x: 0.70, y: -0.15, theta_deg: 0}}
camera:
  config: {X_PB: {translation: [-0.2, 0.0, 1.55]}, focal: !FovDegrees {y: 60}}
  look_at: [0.85, 0.0, 0.73]
task:
  search_target: shaker
