name: ch3_unequal_pd
description: >
  ch3_unequal_sync.yaml's task (c = (1, 2, 1.33)) under uncoupled PD with the same K_P, K_D and
  feedforward K_H, K_C: the baseline of the unequal-c study.
dt: 0.00025
duration: 0.4
agents:
  - {kind: axis, plant: pcb_drill_x}
  - {kind: axis, plant: pcb_drill_y}
  - {kind: axis, plant: pcb_drill_z}
law:
  name: pd
  gains: {k_p: 2069.0, k_d: 1.114, k_h: 3.18e-4, k_c: 3.18e-4}
plan:
  kind: line
  displacement: [6.28, 3.14, 4.71]
  profile: {kind: rest_to_rest, v_max: 120.14, a_max: 1201.4, j_max: 12014.0}
