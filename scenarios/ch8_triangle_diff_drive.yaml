name: ch8_triangle_diff_drive
description: 'Book §8.5 case 1 on wheels: the triangles of ch8_triangle_sync with Pioneer-like differential drives (wheel
  torques by (8.47)-(8.48), only the force along the heading exists), at 50 ms; outside Theorem 8.1, which covers the point
  mass only, so it runs unproven (README Ch. 8).'
mode: lockstep
dt: 0.05
duration: 10.0
agents:
- kind: mobile
  plant: pioneer_p3dx
  initial:
    q:
    - 2.4
    - 0.0
    - 0.0
- kind: mobile
  plant: pioneer_p3dx
  initial:
    q:
    - -1.2
    - 2.078460969
    - 0.0
- kind: mobile
  plant: pioneer_p3dx
  initial:
    q:
    - -1.2
    - -2.078460969
    - 0.0
plan:
  kind: formation
  shape: circumcircle
  R0: 2.4
  Rf: 4.8
  phi0_deg:
  - 0.0
  - 120.0
  - 240.0
  phif_deg:
  - 120.0
  - 240.0
  - 360.0
  guard:
    p_min: 0.2
law:
  name: formation_synchronization
  gains:
    beta: 1.0
    lam: 2.0
    k_eps: 5.0
    k_r: 5.0
    k_p: 10.0
    k_v: 10.0
allow_unproven: true
