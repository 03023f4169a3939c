name: ch3_tracking_pd
description: 'Book Ch.3 Exp.2 baseline (Fig 3.8). Three axes of a PCB drilling machine
  move 6.28 rad each along a 3-D straight line (theta = pi/4, beta = atan(1/sqrt 2):
  c_1 = c_2 = c_3 = 1) on the jerk-limited rest-to-rest profile, under uncoupled PD
  with the same K_P, K_D and feedforward K_H, K_C.

  '
dt: 0.00025
duration: 0.4
agents:
- kind: axis
  plant: pcb_drill_x
- kind: axis
  plant: pcb_drill_y
- kind: axis
  plant: pcb_drill_z
law:
  name: pd
  gains:
    k_p: 2069.0
    k_d: 1.114
    k_h: 0.000318
    k_c: 0.000318
plan:
  kind: line
  displacement:
  - 6.28
  - 6.28
  - 6.28
  profile:
    kind: rest_to_rest
    v_max: 120.14
    a_max: 1201.4
    j_max: 12014.0
