name: ch3_unequal_normalized
description: >
  ch3_unequal_sync.yaml's task (c = (1, 2, 1.33)) with the coupling normalized:
  law.normalize_alpha sets alpha_i = alpha / c_i (= 0.5, 0.25, 0.375), so every agent's own error
  gain in E_i = e_i + alpha_i eps_i is 1 + alpha whatever its c_i; (3.13) with a diagonal alpha,
  as the book allows. The sampled loop is as stable as with equal c (spectral radius 0.845). The
  book's K_C, Delta_C do not cover the axes' viscous C (Theorem 3.2), as in the other Ch.3 runs.
allow_unproven: [Theorem 3.2]
dt: 0.00025
duration: 0.4
agents:
  - {kind: axis, plant: pcb_drill_x}
  - {kind: axis, plant: pcb_drill_y}
  - {kind: axis, plant: pcb_drill_z}
law:
  name: synchronous_tracking
  normalize_alpha: true
  gains: {alpha: 0.5, k_p: 2069.0, k_d: 1.114, k_e: 0.955, k_h: 3.18e-4, k_c: 3.18e-4, delta_h: 1.59e-4, delta_c: 1.59e-4, robust_width: 0.0}
plan:
  kind: line
  displacement: [6.28, 3.14, 4.71]
  profile: {kind: rest_to_rest, v_max: 120.14, a_max: 1201.4, j_max: 12014.0}
