name: ch8_realtime_formation
description: 20 point-mass robots of §8.4 in realtime at 20 Hz on a slower morph (tau_m 3 s), with gains the 50 ms loop is
  checked stable for; the planner abandons a robot whose messages stop for 0.3 s (a killed controller).
mode: realtime
dt: 0.05
duration: 8.0
agents:
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 0.575
    yaw_inertia_kgm2: 0.023958
  initial:
    q:
    - 49.38441703
    - 14.079101854
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 0.65
    yaw_inertia_kgm2: 0.027083
  initial:
    q:
    - 44.550326209
    - 40.859144977
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 0.725
    yaw_inertia_kgm2: 0.030208
  initial:
    q:
    - 35.355339059
    - 63.639610307
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 0.8
    yaw_inertia_kgm2: 0.033333
  initial:
    q:
    - 22.699524987
    - 80.190587177
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 0.875
    yaw_inertia_kgm2: 0.036458
  initial:
    q:
    - 7.821723252
    - 88.891950654
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 0.95
    yaw_inertia_kgm2: 0.039583
  initial:
    q:
    - -7.821723252
    - 88.891950654
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.025
    yaw_inertia_kgm2: 0.042708
  initial:
    q:
    - -22.699524987
    - 80.190587177
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.1
    yaw_inertia_kgm2: 0.045833
  initial:
    q:
    - -35.355339059
    - 63.639610307
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.1749999999999998
    yaw_inertia_kgm2: 0.048958
  initial:
    q:
    - -44.550326209
    - 40.859144977
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.25
    yaw_inertia_kgm2: 0.052083
  initial:
    q:
    - -49.38441703
    - 14.079101854
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.325
    yaw_inertia_kgm2: 0.055208
  initial:
    q:
    - -49.38441703
    - -14.079101854
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.4
    yaw_inertia_kgm2: 0.058333
  initial:
    q:
    - -44.550326209
    - -40.859144977
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.475
    yaw_inertia_kgm2: 0.061458
  initial:
    q:
    - -35.355339059
    - -63.639610307
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.55
    yaw_inertia_kgm2: 0.064583
  initial:
    q:
    - -22.699524987
    - -80.190587177
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.625
    yaw_inertia_kgm2: 0.067708
  initial:
    q:
    - -7.821723252
    - -88.891950654
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.7
    yaw_inertia_kgm2: 0.070833
  initial:
    q:
    - 7.821723252
    - -88.891950654
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.775
    yaw_inertia_kgm2: 0.073958
  initial:
    q:
    - 22.699524987
    - -80.190587177
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.8499999999999999
    yaw_inertia_kgm2: 0.077083
  initial:
    q:
    - 35.355339059
    - -63.639610307
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 1.925
    yaw_inertia_kgm2: 0.080208
  initial:
    q:
    - 44.550326209
    - -40.859144977
    - 0.0
- kind: mobile
  plant:
    model: point_mass
    mass_kg: 2.0
    yaw_inertia_kgm2: 0.083333
  initial:
    q:
    - 49.38441703
    - -14.079101854
    - 0.0
plan:
  kind: formation
  shape: superellipse
  a: 50.0
  b: 90.0
  m0: 1.0
  mf: 0.125
  tau_m: 3.0
  phi_deg:
  - 9.0
  - 27.0
  - 45.0
  - 63.0
  - 81.0
  - 99.0
  - 117.0
  - 135.0
  - 153.0
  - 171.0
  - 189.0
  - 207.0
  - 225.0
  - 243.0
  - 261.0
  - 279.0
  - 297.0
  - 315.0
  - 333.0
  - 351.0
  guard: none
law:
  name: formation_synchronization
  gains:
    beta: 1.0
    lam: 1.0
    k_eps: 1.0
    k_r: 5.0
    k_p: 2.0
    k_v: 2.0
supervision:
  silence_s: 0.3
  lookahead_steps: 2
check:
  points: 6
  max_delay_steps: 2
