name: ch5_four_arms_ablation
description: >
  Book Ch.5 simulation (Sec 5.5): four planar 2-link arms (0.3 m, 1 kg uniform rods,
  horizontal plane, no friction) on a ring 1-2-3-4-1 under the adaptive law with beta = 0 but K_eps
  = 1 kept (ablation) in Cartesian space through the Jacobian, with the book's gains. Each tool
  follows (5.33) from its Table 5.2 start to its goal (the formation turns 0.02 rad clockwise on
  circles R = 5 m and R + D = 6 m); c = [6, 5, 5, 6] (5.31). phi = 0.15 rad (the book gives none;
  README). Bases are placed so the tools start on the plan (base: auto); theta_hat(0) from l = 0.2
  m, m = 0.8 kg (Sec 5.5).
dt: 0.001
duration: 5.0
sim: {integrator: rk4, substeps: 2}
agents:
  - {kind: arm, plant: &arm {urdf: planar_2link, gravity: false}, initial: {q: [2.094395, -0.523599]}}   # Table 5.3
  - {kind: arm, plant: *arm, initial: {q: [2.094395, -0.523599]}}
  - {kind: arm, plant: *arm, initial: {q: [2.094395, -1.047198]}}
  - {kind: arm, plant: *arm, initial: {q: [2.094395, -1.047198]}}
law:
  name: adaptive_synchronization
  gains: {lam: 10.0, beta: 0.0, k_r: 1.0, k_eps: 1.0, gamma: 0.1}
  model: {regressor: two_link_planar, task: cartesian, frame: tool, axes: [0, 1], base: auto,
          theta: [0.042667, 0.010667, 0.016]}
plan:
  kind: waypoints
  profile: {kind: exponential, time_constant: 1.0}
  coupling: [6.0, 5.0, 5.0, 6.0]
  points:            # [x_i(0), x_i(f)] in m: Table 5.2 with R = 5, D = 1, phi = 0.15, phi -+ 0.02
    - [[-0.747191, 4.943855], [-0.648171, 4.957809]]
    - [[-0.896629, 5.932626], [-0.777805, 5.949371]]
    - [[0.747191, 4.943855], [0.845912, 4.927924]]
    - [[0.896629, 5.932626], [1.015094, 5.913509]]
