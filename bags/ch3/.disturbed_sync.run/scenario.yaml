name: ch3_disturbed_sync
description: 'Book Ch.3 Fig 3.11: Exp.2 under the synchronous tracking controller
  (3.26), alpha = 0.5, with +1 A added to axis 3''s current from 90 to 130 ms. Three
  axes of a PCB drilling machine move 6.28 rad each along a 3-D straight line (theta
  = pi/4, beta = atan(1/sqrt 2): c_1 = c_2 = c_3 = 1).

  '
allow_unproven:
- Theorem 3.2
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
  name: synchronous_tracking
  gains:
    alpha: 0.5
    k_p: 2069.0
    k_d: 1.114
    k_e: 0.955
    k_h: 0.000318
    k_c: 0.000318
    delta_h: 0.000159
    delta_c: 0.000159
    robust_width: 0.0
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
disturbances:
- agent: 3
  start: 0.09
  end: 0.13
  amplitude: 1.0
