# The manifold particle filter demo (thesis ch. 6): the WAM pushes a pop-tart box with
# its palm; the box moves by the quasi-static pusher (object_mode: kinematic) or by
# MultibodyPlant contact (object_mode: physics); the hand's contact sensors feed a
# manifold particle filter, and Meshcat draws its particles next to the true box.
# The belief starts from the box's `uncertainty`; the true box is where the file puts it.
name: mpf_push
description: The WAM pushes a pop-tart box while a manifold particle filter tracks it from contact sensors.
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: box, type: poptart_box, pose: {x: 0.78, y: 0.01, theta_deg: 8},
     uncertainty: {sigma_xy: 0.01, sigma_theta: 0.15, samples: 300}}
camera:
  config: {X_PB: {translation: [0.1, 0.0, 1.6], rotation: !Rpy {deg: [-135, 0, -90]}}}
task:
  demo: mpf
  push: {target: box, approach_deg: 0, distance: 0.17, standoff: 0.10, height: 0.06, speed: 0.05}
simulation: {object_mode: kinematic}
