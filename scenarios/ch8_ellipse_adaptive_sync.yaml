name: ch8_ellipse_adaptive_sync
description: 'Book §8.5 case 2: three Pioneer-like robots (point mass, 9 kg) start in a line and spread on arcs of growing
  ellipses (a 3 -> 5 m, b 1 -> 3 m), adaptive-mass synchronous control (8.28)-(8.31) from M_hat(0) = 0, Gamma 0.1, 200 ms;
  robot 2 starts on the x axis, so c is guarded (p_min 0.2); runs unproven like case 1 (README Ch. 8).'
mode: lockstep
dt: 0.2
duration: 10.0
agents:
- kind: mobile
  plant: pioneer_point_mass
  initial:
    q:
    - 2.945941518
    - 0.188982237
    - 0.0
- kind: mobile
  plant: pioneer_point_mass
  initial:
    q:
    - 3.0
    - 0.0
    - 0.0
- kind: mobile
  plant: pioneer_point_mass
  initial:
    q:
    - 2.945941518
    - -0.188982237
    - 0.0
plan:
  kind: formation
  shape: ellipse_arcs
  a0: 3.0
  af: 5.0
  b0: 1.0
  bf: 3.0
  alpha0_deg:
  - 30.0
  - 0.0
  - -30.0
  alphaf_deg:
  - 75.0
  - -25.0
  - -75.0
  guard:
    p_min: 0.2
law:
  name: adaptive_formation_synchronization
  gains:
    beta: 1.0
    lam: 1.3
    k_eps: 1.0
    k_r: 10.0
    k_p: 10.0
    k_v: 10.0
    gamma: 0.1
  model:
    mass: 0.0
allow_unproven: true
