name: ch3_live_tuning
description: >
  Live tuning demo (issue 3 §5): the three PCB drilling axes of the Ch.3 tracking experiment under
  the synchronous tracking controller (3.26), in realtime mode (the sim steps on a steady 250 Hz
  timer), moving back and forth until Ctrl-C. The move is the jerk-limited rest-to-rest profile
  of 6.28 rad per axis (slower than the book's: 0.41 s long, so a 250 Hz loop tracks it); with
  plan.repeat = 2 s it runs forward over [0, 1] s, then the same move backwards in time over
  [1, 2] s (x_d, x_d', x_d'' continuous, 0.59 s of rest at each end), and again. The gains are
  the book's structure at 250 Hz, low enough to stay stable when commands arrive one or two
  periods late (realtime on a loaded machine: offline check with a 2-step delay, alpha <= 1);
  alpha = 0.5.
  Change them while it runs: `synctl param set --all-agents alpha 1.0`, and watch `synctl watch`.
  duration is the scenario maximum, one hour: stop earlier with Ctrl-C.
mode: realtime
dt: 0.004
duration: 3600.0
agents:
  - {kind: axis, plant: pcb_drill_x}
  - {kind: axis, plant: pcb_drill_y}
  - {kind: axis, plant: pcb_drill_z}
law:
  name: synchronous_tracking
  gains: {alpha: 0.5, k_p: 0.6, k_d: 0.01, k_e: 0.005, k_h: 3.18e-4, k_c: 3.18e-4, delta_h: 1.59e-4, delta_c: 1.59e-4, robust_width: 1.0}
plan:
  kind: line
  displacement: [6.28, 6.28, 6.28]
  profile: {kind: rest_to_rest, v_max: 30.0, a_max: 300.0, j_max: 3000.0}
  repeat: 2.0
faults: {stale_after_steps: 10, policy: hold}
