name: ch3_unequal_sync
description: >
  The Ch.3 tracking experiment on a 3-D line that is not the diagonal: the axes move 6.28, 3.14
  and 4.71 rad, so c_i = D_max / D_i = (1, 2, 1.33) (3.9), under (3.26) in the book's form with the
  book's gains, alpha = 0.5. Outside its guarantees: agent 2's own error gain 1 + alpha c_2 = 2
  doubles its K_P and K_D, and at 4 kHz the sampled loop is unstable during the move (launch.sh
  --check: spectral radius 1.003, largest stable alpha 0.498); the drive limit bounds the growing
  oscillation, a limit cycle between the +-15 A limits that the run-time watch names at step 300. It runs (allow_unproven) to show that
  the watch fails it; ch3_unequal_normalized.yaml is the same task inside its guarantees.
allow_unproven: true
dt: 0.00025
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
  displacement: [6.28, 3.14, 4.71]
  profile: {kind: rest_to_rest, v_max: 120.14, a_max: 1201.4, j_max: 12014.0}
