name: ch5_crs_sync
description: >
  Book Ch.5 experiment (Sec 5.4, Figs 5.3-5.7): two CRS A460 arms (waist, shoulder, elbow; wrist and
  gripper lumped at the forearm tip) under adaptive synchronization (5.13-5.16) in joint space with
  the book's gains and theta_hat(0) = 0. Each moves from its Table 5.1 initial to its final joint
  angles by a cubic polynomial; c = 1, so eps = e_1 - e_2 per joint, as in the book. Each arm
  carries half of a 1 kg shared part at its tool (the book's compliant grippers).
dt: 0.001            # the book gives no sample time; 1 kHz is the A460 controller's servo rate
duration: 4.0
sim: {integrator: rk4, substeps: 2}
agents:
  - kind: arm
    plant: &crs {urdf: crs_a460_3dof, gravity: true, viscous: [1.5, 1.5, 0.8], payload: {mass: 0.5, frame: tool}}
    initial: {q: [1.27992, 1.053009, -2.963779]}      # (73.334, 60.333, -169.812) deg, Table 5.1
  - kind: arm
    plant: *crs
    initial: {q: [0.266198, 1.251104, -3.17615]}      # (15.252, 71.683, -181.980) deg
law:
  name: adaptive_synchronization
  gains: {lam: 5.0, beta: 8.0, k_r: [80.0, 80.0, 100.0], k_eps: 10.0, gamma: 0.3}
  model: {regressor: crs_a460, theta: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
plan:
  kind: waypoints
  profile: {kind: cubic}
  times: [0.0, 3.0]    # the book does not say; its plots run 0-4 s and settle before the end
  points:
    - [[1.27992, 1.053009, -2.963779], [1.570796, 1.110186, -3.049596]]     # -> (90, 63.609, -174.729) deg
    - [[0.266198, 1.251104, -3.17615], [-0.051889, 1.293411, -3.230744]]    # -> (-2.973, 74.107, -185.108) deg
