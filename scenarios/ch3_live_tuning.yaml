name: ch3_live_tuning
description: >
  Live tuning demo (issue 3 §5): the three PCB drilling axes of the Ch.3 tracking experiment under
  the synchronous tracking controller (3.26), in realtime mode (the sim steps on a steady 100 Hz
  timer), moving back and forth until Ctrl-C. The move is the jerk-limited rest-to-rest profile
  of 6.28 rad per axis (slower than the book's: 0.41 s long, so a 100 Hz loop tracks it); with
  plan.repeat = 2 s it runs forward over [0, 1] s, then the same move backwards in time over
  [1, 2] s (x_d, x_d', x_d'' continuous, 0.59 s of rest at each end), and again. 100 Hz, not
  faster: on this 2-core machine commands reach the sim up to 8-20 periods late at 250 Hz (more
  than 2 periods on 16-23 % of the steps) and on time at 100 Hz. The gains are the book's
  structure, low enough for one period of command delay: K_H, K_C and the robust bounds Delta_H,
  Delta_C are chosen from these axes' H and C (Theorem 3.2 holds: K_H - Delta_H <= H_i <= K_H +
  Delta_H, likewise C) and the robust term's tanh width of 5 rad/s keeps its slope low.
  launch.sh --check proves it (neighbour data up to 4 and commands up to 1 period old).
  alpha = 0.5. Change the gains while it runs: `synctl param set --all-agents alpha 1.0`, and
  watch `synctl watch`; a change that would take the loop outside its guarantees is refused.
  duration is the scenario maximum, one hour: stop earlier with Ctrl-C.
mode: realtime
dt: 0.01
sim: {integrator: rk4, substeps: 10}   # h = 1 ms keeps the friction's rest stiffness F_c / (H v_s) h = 2.2 inside RK4 (2.8)
duration: 3600.0
agents:
  - {kind: axis, plant: pcb_drill_x}
  - {kind: axis, plant: pcb_drill_y}
  - {kind: axis, plant: pcb_drill_z}
law:
  name: synchronous_tracking
  gains: {alpha: 0.5, k_p: 0.2, k_d: 0.01, k_e: 0.001, k_h: 3.76e-4, k_c: 5.0e-4, delta_h: 1.0e-4, delta_c: 1.5e-4, robust_width: 5.0}
plan:
  kind: line
  displacement: [6.28, 6.28, 6.28]
  profile: {kind: rest_to_rest, v_max: 30.0, a_max: 300.0, j_max: 3000.0}
  repeat: 2.0
faults: {stale_after_steps: 10, policy: hold}
