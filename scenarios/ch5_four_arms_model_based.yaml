name: ch5_four_arms_model_based
description: >
  Book Ch.5 simulation setup (Sec 5.5) under model-based cross-coupling control (4.12) with the true
  theta (the URDF's own): the run along which test_ch5.py checks that the Lyapunov function (4.14)
  does not increase. Four planar 2-link arms (0.3 m, 1 kg uniform rods, horizontal plane, no
  friction) on a ring 1-2-3-4-1 in Cartesian space through the Jacobian, with the book's gains; each
  tool follows (5.33) from its Table 5.2 start (phi = 0.15 rad) to its goal; c = [6, 5, 5, 6]
  (5.31).
dt: 0.001
duration: 2.0
sim: {integrator: rk4, substeps: 2}
agents:
  - {kind: arm, plant: &arm {urdf: planar_2link, gravity: false}, initial: {q: [2.094395, -0.523599]}}   # Table 5.3
  - {kind: arm, plant: *arm, initial: {q: [2.094395, -0.523599]}}
  - {kind: arm, plant: *arm, initial: {q: [2.094395, -1.047198]}}
  - {kind: arm, plant: *arm, initial: {q: [2.094395, -1.047198]}}
law:
  name: model_based_synchronization
  gains: {lam: 10.0, beta: 100.0, k_r: 1.0, k_eps: 1.0}
  model: {regressor: two_link_planar, task: cartesian, frame: tool, axes: [0, 1], base: auto}
plan:
  kind: waypoints
  profile: {kind: exponential, time_constant: 1.0}
  coupling: [6.0, 5.0, 5.0, 6.0]
  points:            # [x_i(0), x_i(f)] in m: Table 5.2 with R = 5, D = 1, phi = 0.15, phi -+ 0.02
    - [[-0.747191, 4.943855], [-0.648171, 4.957809]]
    - [[-0.896629, 5.932626], [-0.777805, 5.949371]]
    - [[0.747191, 4.943855], [0.845912, 4.927924]]
    - [[0.896629, 5.932626], [1.015094, 5.913509]]
