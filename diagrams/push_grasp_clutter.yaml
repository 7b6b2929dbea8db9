# Push-grasping in high clutter under pose uncertainty (thesis ch. 2): the
# juice bottle's pose is known to about 1.5 cm / 0.1 rad (30 samples, drawn as
# translucent copies in the replay). No static grasp encloses every sample,
# but a push-grasp funnels all of them into the hand without touching the
# neighbours. Run: drake-push demo diagrams/push_grasp_clutter.yaml --html out/pg.html
name: push_grasp_clutter
description: The WAM push-grasps an uncertain juice bottle among close clutter on a table.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: target, type: juice_bottle, pose: {x: 0.72, y: 0.0, theta_deg: 0},
     uncertainty: {sigma_xy: 0.015, sigma_theta: 0.1, samples: 30}}
  - {name: can, type: soda_can, pose: {x: 0.66, y: 0.215, theta_deg: 0}}
  - {name: poptarts, type: poptart_box, pose: {x: 0.70, y: -0.215, theta_deg: 20}}
  - {name: bottle, type: juice_bottle, pose: {x: 0.98, y: 0.20, theta_deg: 0}}
  - {name: shaker, type: salt_shaker, pose: {x: 0.97, y: -0.17, theta_deg: 0}}
  - {name: battery, type: battery_pack, pose: {x: 0.52, y: 0.24, theta_deg: 70}}
  - {name: big_box, type: large_box, pose: {x: 1.08, y: -0.45, theta_deg: 10}}
camera:
  config: {X_PB: {translation: [0.1, 0.0, 1.6], rotation: !Rpy {deg: [-135, 0, -90]}}}
task:
  grasp_target: target
