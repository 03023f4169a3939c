name: paper_master_slave_adaptive
description: >
  The nonlinear-dynamics paper's claim C3 (Fig. 5) as a graph: two 3-DOF arms in the vertical plane
  (paper_3link, the assumed arm of scenarios/analysis/paper_assumed.yaml), master and slave. The master tracks
  harmonic joint goals with its known model; the slave carries a 1 kg payload it does not know
  (theta_hat(0) = the URDF's parameters) and follows the master by the adaptive synchronization law
  (22)-(24), reading only the master's published signal (topology leader_follower).
dt: 0.001
duration: 6.0
sim: {integrator: rk4, substeps: 1}
topology: {kind: leader_follower}
agents:
  - kind: arm
    plant: {urdf: paper_3link, viscous: 0.2}
    initial: {q: [0.0, 0.0, 0.0]}
  - kind: arm
    plant: {urdf: paper_3link, viscous: 0.2, payload: {mass: 1.0, frame: tool}}
    initial: {q: [0.3, -0.3, 0.2]}
law:
  name: master_slave_adaptive
  gains: {r: 5.0, kp: 100.0, kv: 20.0, gamma: 0.5}
  model: {regressor: pinocchio}
plan:
  kind: harmonic
  omega: 3.141592653589793
  A: [[0.6, 0.5, 0.4], [0.6, 0.5, 0.4]]
