# THE ASSUMED CONFIGURATION of the nonlinear-dynamics paper (the second seed).
#
# The paper's equations (1)-(9), Tables 1-2 (but one row) and all figure data were lost in
# extraction: every number below is assumed, chosen once from physical reasoning before the
# sweeps were run (README "Master-slave manipulators and their nonlinear dynamics" says why each).
# Nothing here was tuned to a number of the paper. `scripts/analyze.sh` reads the cases;
# the graph scenario paper_master_slave_adaptive.yaml uses the 3-DOF arm of the same file family.
#
# Units: rad, rad/s, N m, N m s/rad, kg, m, s. The URDFs mount the arms in the vertical x-z plane
# (their joints turn about world y), so q = 0 hangs.

two_link: &two_link
  urdf: paper_2link          # uniform rods 1.0 m 4.0 kg and 0.8 m 3.0 kg (Table 1 lost)
  gravity: [0.0, 0.0, -9.80665]  # the URDF mounts the arm in the vertical x-z plane, q = 0 hanging

stribeck: &stribeck
  viscous: 0.5               # F_v; the F_v sweep replaces it over [0, 4.15]
  coulomb: 0.5               # F_c
  static: 1.0                # F_s: break-away twice the sliding level
  stribeck_velocity: 0.1     # v_s
  smoothing: 0.05            # eps of tanh(q'/eps) for sgn(q') (recorded: chaos indicators depend on it)

opcl_gains: &opcl_gains
  kp: [5.0, 2.0]             # light entrainment: about 1/8 of the arm's gravity stiffness m g l_c
  kd: [0.5, 0.2]
  gain: 1.0                  # amplifier kappa
  limit: [60.0, 20.0]        # limiter L: drives of 60 and 20 N m

integration: &integration
  steps_per_period: 256      # RK4 h = T/256 = 7.8 ms at T = 2 s (the friction's slope F_s/eps needs h < 14 ms)
  transient_periods: 200
  sampled_periods: 200
  samples_per_period: 16

cases:
  opcl_swing:
    description: 2-link arm, improved OPCL, small swing about hanging (Figs 6-8; the F_v sweep's base)
    system: opcl
    arm: *two_link
    friction: *stribeck
    controller:
      omega: 3.141592653589793   # goal period T = 2 s
      A: [0.5, 0.8]              # goal sin coefficients (the feed-forward coefficients A)
      B: [0.0, 0.0]              # goal cos coefficients (B)
      offset: [0.0, 0.0]
      rate: [0.0, 0.0]
      <<: *opcl_gains
    initial: {q: [0.0, 0.0], v: [0.0, 0.0]}
    integration: *integration
    section: {kind: stroboscopic}

  opcl_rotation:
    description: 2-link arm, improved OPCL, giant rotation of link 1 (one turn per period), link 2 aligned
    system: opcl
    arm: *two_link
    friction: *stribeck
    controller:
      omega: 3.141592653589793
      A: [0.0, 0.0]
      B: [0.0, 0.0]
      offset: [0.0, 0.0]
      rate: [3.141592653589793, 0.0]
      kp: [50.0, 20.0]           # a rotation through the top needs the full entrainment
      kd: [5.0, 2.0]
      gain: 1.0
      limit: [60.0, 20.0]
    initial: {q: [0.0, 0.0], v: [3.141592653589793, 0.0]}
    integration: *integration
    section: {kind: stroboscopic}

  neuron_swing:
    description: 2-link arm driven at joint 2 by a Matsuoka half-centre oscillator (Fig. 3)
    system: neuron
    arm: *two_link
    friction: *stribeck
    controller:
      tau_r: 0.25                # s: rise time constant
      tau_a: 0.5                 # s: adaptation; 1 + tau_r/tau_a = 1.5 < w < 1 + beta = 3.5
      beta: 2.5
      w: 2.0
      s: 1.0
      feedback: 0.0              # 1/rad: joint 2's angle into the neurons (0: the oscillator drives alone)
      torque: 2.0                # N m per unit of output: the "well-tuned parameter" (4 N m no longer settles)
    initial: {q: [0.0, 0.0], v: [0.0, 0.0]}
    integration: {steps_per_period: 128, transient_periods: 30, sampled_periods: 30, samples_per_period: 16}
    section: {kind: event, joint: 2, direction: up}

  mrac_pd_swing:
    description: 2-link arm as the slave of per-joint reference models under MRAC-PD (Fig. 4), small swing
    system: mrac_pd
    arm: *two_link
    friction: *stribeck
    controller:
      omega: 3.141592653589793   # reference input r = A sin(omega t), period 2 s
      A: [0.3, 0.4]
      zeta: 0.9                  # reference model: well damped,
      omega_n: 6.0               # and faster than r
      rate_0: 200.0              # adaptation rates lambda_0..2 (the gains start at 0)
      rate_1: 200.0
      rate_2: 200.0
    initial: {q: [0.0, 0.0], v: [0.0, 0.0]}
    integration: {steps_per_period: 256, transient_periods: 60, sampled_periods: 20, samples_per_period: 16}
    section: {kind: stroboscopic}
