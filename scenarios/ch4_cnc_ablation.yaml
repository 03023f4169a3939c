name: ch4_cnc_ablation
description: >
  Book Ch.4 case study (Sec 4.4, Fig 4.5): the x-y table of a CNC turret punch / plasma cutter
  ablation: adaptive synchronization with beta = 0 but K_eps = 8 kept. x moves 500 mm in 4 s, y 300
  mm out and back (reversing at 2 s), both with trapezoidal velocity (Fig 4.3); c_1 = c_2 = 1, so
  the synchronization error is e_1 - e_2 as in the book. State: carriage m; effort: motor N m.
dt: 0.001            # the book samples at 100 Hz; its gains need dt << 2 H / k_r = 8 ms (README)
duration: 4.5
agents:
  - {kind: axis, plant: cnc_table_x}
  - {kind: axis, plant: cnc_table_y}
law:
  name: adaptive_synchronization
  gains: {lam: 5.0, k_r: 100.0, beta: 0.0, k_eps: 8.0, gamma: 0.001}
  model: {regressor: axis, theta: [0.0, 0.0]}    # theta_hat(0) = [H_hat, C_hat] = 0, as in the book
plan:
  kind: waypoints
  profile: {kind: trapezoidal, accel: 0.5}      # m/s^2; the book gives none (README)
  times: [[0.0, 4.0], [0.0, 2.0, 4.0]]
  points: [[0.0, 0.5], [0.0, 0.3, 0.0]]
