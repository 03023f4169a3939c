name: ch3_setpoint_pd
description: 'Book Ch.3 Exp.1 baseline (Fig 3.5). Three axes of a PCB drilling machine
  move 6.28 rad each along a 3-D straight line (theta = pi/4, beta = atan(1/sqrt 2):
  c_1 = c_2 = c_3 = 1) as a setpoint step, under standard uncoupled PD with the same
  K_P, K_D.

  '
dt: 0.00025
duration: 0.6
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
plan:
  kind: line
  displacement:
  - 6.28
  - 6.28
  - 6.28
  profile:
    kind: setpoint
