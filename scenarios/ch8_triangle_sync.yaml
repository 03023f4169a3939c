name: ch8_triangle_sync
description: 'Book §8.5 case 1: three Pioneer-like robots (point mass, 9 kg) on equilateral triangles that grow (R 2.4 ->
  4.8 m) and turn rigidly by +120 deg (the book''s printed phi schedule is degenerate, see README), 200 ms sampling, the book''s
  gains; with a 9 kg robot they are outside Theorem 8.1 and the 200 ms loop''s margin, so it runs unproven (README Ch. 8).'
mode: lockstep
dt: 0.2
duration: 10.0
agents:
- kind: mobile
  plant: pioneer_point_mass
  initial:
    q:
    - 2.4
    - 0.0
    - 0.0
- kind: mobile
  plant: pioneer_point_mass
  initial:
    q:
    - -1.2
    - 2.078460969
    - 0.0
- kind: mobile
  plant: pioneer_point_mass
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
