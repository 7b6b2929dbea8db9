# Push-grasping with contact feedback (thesis ch. 6.1, Fig. 6.1): the juice bottle's pose is
# known only to about 3 cm / 0.3 rad, so a push-grasp that captures the whole belief needs a long
# push. The planner starts a push whose capture region holds 70% of the belief; the hand's
# contact sensors feed a manifold particle filter, and once the fingers feel the bottle the
# belief shrinks, the push still needed gets shorter and the hand closes early (in Drake's
# physics: the bottle is a free body). The replay draws the particle cloud shrinking and the
# remaining push (red bar). The true bottle is where this file puts it; the belief's mean is
# drawn from the uncertainty. Run: drake-push demo diagrams/feedback_push_grasp.yaml --html out/fpg.html
name: feedback_push_grasp
description: A push-grasp under wide pose uncertainty that stops early when the contact sensors feel the bottle.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: target, type: juice_bottle, pose: {x: 0.76, y: 0.02, theta_deg: 0},
     uncertainty: {sigma_xy: 0.03, sigma_theta: 0.3, samples: 50}}
  - {name: can, type: soda_can, pose: {x: 0.66, y: 0.32, theta_deg: 0}}
  - {name: poptarts, type: poptart_box, pose: {x: 1.02, y: -0.30, theta_deg: 20}}
camera:
  config: {X_PB: {translation: [0.1, 0.0, 1.6], rotation: !Rpy {deg: [-135, 0, -90]}}}
task:
  demo: feedback_push_grasp
  grasp_target: target
simulation: {object_mode: physics, plant: {time_step: 0.002}}
