name: ch3_setpoint_sync
description: 'Book Ch.3 Exp.1 (Figs 3.3-3.4). Three axes of a PCB drilling machine
  move 6.28 rad each along a 3-D straight line (theta = pi/4, beta = atan(1/sqrt 2):
  c_1 = c_2 = c_3 = 1) as a setpoint step, under the setpoint synchronization controller
  (3.16), alpha = 0.5.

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
  name: setpoint_synchronization
  gains:
    alpha: 0.5
    k_p: 2069.0
    k_d: 1.114
    k_e: 0.955
plan:
  kind: line
  displacement:
  - 6.28
  - 6.28
  - 6.28
  profile:
    kind: setpoint
