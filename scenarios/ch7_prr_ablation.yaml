name: ch7_prr_ablation
description: >
  Book Ch.7 (Sec 7.4, Figs 7.3-7.4, Table 7.2): the three sliders of a P-R-R planar parallel
  manipulator move its platform around the triangle of poses (5 mm, 5 mm, 44.3 deg) ->
  (45, 70, 44.3) -> (60, 30, 42.3) -> back, at up to 0.3 m/s in 0.9 s, under the robust
  cross-coupled synchronization law (7.14)-(7.15) with c_i = 1/q_i^d. ABLATION: beta = k_eps = 0
  (no coupling), every other gain as in ch7_prr_sync, so the difference is what the coupling buys. The plant is the closed chain (Pinocchio tree + loop closures), the law's model
  the book's diagonal (7.2). State: slider m; effort: motor current A. Our gains, by the Ch.6
  recipe (README "Chapter 7": why not Table 7.1's).
dt: 0.001            # the book gives no sample time; 1 kHz, as Ch.6
duration: 1.1
sim: {substeps: 2}   # RK4 at 0.5 ms: the drives' presliding friction (F_c / v_s / H = 3100 /s) needs h < 2.78 / 3100 s
agents:
  - {kind: prr, plant: {mechanism: ch7_prr, chain: 1}, initial: {q: [0.015899756]}}   # the first pose's inverse kinematics (m)
  - {kind: prr, plant: {mechanism: ch7_prr, chain: 2}, initial: {q: [0.103979708]}}
  - {kind: prr, plant: {mechanism: ch7_prr, chain: 3}, initial: {q: [0.102033231]}}
law:
  name: robust_synchronization
  # K^H, K^C: the sliders' calibrated diagonal H (0.334 A s^2/m), C (0.105 A s/m) to two digits;
  # Delta^H, Delta^C bound the rest (the chains' coupling is under 0.1 % of H); K^s covers the
  # drives' Coulomb friction (0.1 A) that (7.2) leaves out; k_r / H = 120 /s; beta = Lambda;
  # k_eps sets c^2 k_eps ~ 1e4 A/m at c = 25 /m, as Ch.6's c^2 k_eps.
  gains: {beta: 0.0, lam: 50.0, k_eps: 0.0, k_r: 40.0, k_h: 0.33, k_c: 0.10, delta_h: 0.02, delta_c: 0.02, k_s: 0.15, robust_width: 0.002}
plan:
  kind: platform
  mechanism: ch7_prr
  poses: [[0.005, 0.005, 44.3], [0.045, 0.070, 44.3], [0.060, 0.030, 42.3], [0.005, 0.005, 44.3]]
  profile: {speed: 0.3, accel: 3.0}   # m/s, m/s^2: 0.9 s around, as Figs 7.3-7.4 (README)
