name: ch3_tracking_sync
description: >
  Book Ch.3 Exp.2 (Figs 3.6-3.7; alpha = 0.1 and 1 with --set law.gains.alpha=..., Figs
  3.9-3.10). Three axes of a PCB drilling machine move 6.28 rad each along a 3-D straight line
  (theta = pi/4, beta = atan(1/sqrt 2): c_1 = c_2 = c_3 = 1) on the jerk-limited rest-to-rest
  profile, under the synchronous tracking controller (3.26), alpha = 0.5.
# The book's K_C, Delta_C (Sec 3.5) do not cover these axes' viscous C (Theorem 3.2 needs
# Delta_C >= |K_C - C_i|: 1.59e-4 against 2.8e-4 and 1.8e-4 on x and y); kept, to reproduce the
# book. launch.sh --check prints every condition; the sampled loop is stable (spectral radius
# 0.85 at most), and a sampled-loop instability would still be refused.
allow_unproven: [Theorem 3.2]
dt: 0.00025          # the book's 4 kHz position loop
duration: 0.4
agents:
  - {kind: axis, plant: pcb_drill_x}
  - {kind: axis, plant: pcb_drill_y}
  - {kind: axis, plant: pcb_drill_z}
law:
  name: synchronous_tracking
  gains: {alpha: 0.5, k_p: 2069.0, k_d: 1.114, k_e: 0.955, k_h: 3.18e-4, k_c: 3.18e-4, delta_h: 1.59e-4, delta_c: 1.59e-4, robust_width: 0.0}
plan:
  kind: line
  displacement: [6.28, 6.28, 6.28]
  profile: {kind: rest_to_rest, v_max: 120.14, a_max: 1201.4, j_max: 12014.0}
