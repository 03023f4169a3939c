/agent_1/controller:
  ros__parameters:
    alpha: 0.1
    closed: true
    delta_c: 0.000159
    delta_h: 0.000159
    dt_ns: 250000
    expect_recorder: true
    fault_policy: hold
    index: 1
    k_c: 0.000318
    k_d: 1.114
    k_e: 0.955
    k_h: 0.000318
    k_p: 2069.0
    law: synchronous_tracking
    lockstep_timeout: 10.0
    mode: lockstep
    n: 3
    n_dof: 1
    robust_width: 0.0
    stale_after_steps: 10
    use_sim_time: true
/agent_2/controller:
  ros__parameters:
    alpha: 0.1
    closed: true
    delta_c: 0.000159
    delta_h: 0.000159
    dt_ns: 250000
    expect_recorder: true
    fault_policy: hold
    index: 2
    k_c: 0.000318
    k_d: 1.114
    k_e: 0.955
    k_h: 0.000318
    k_p: 2069.0
    law: synchronous_tracking
    lockstep_timeout: 10.0
    mode: lockstep
    n: 3
    n_dof: 1
    robust_width: 0.0
    stale_after_steps: 10
    use_sim_time: true
/agent_3/controller:
  ros__parameters:
    alpha: 0.1
    closed: true
    delta_c: 0.000159
    delta_h: 0.000159
    dt_ns: 250000
    expect_recorder: true
    fault_policy: hold
    index: 3
    k_c: 0.000318
    k_d: 1.114
    k_e: 0.955
    k_h: 0.000318
    k_p: 2069.0
    law: synchronous_tracking
    lockstep_timeout: 10.0
    mode: lockstep
    n: 3
    n_dof: 1
    robust_width: 0.0
    stale_after_steps: 10
    use_sim_time: true
/planner:
  ros__parameters:
    closed: true
    dt_ns: 250000
    expect_recorder: true
    mode: lockstep
    n: 3
    scenario_file: /work/main/bags/ch3/.tracking_sync_alpha_0.1.run/scenario.yaml
    start_positions:
    - 0.0
    - 0.0
    - 0.0
    steps: 1600
    use_sim_time: true
/sim:
  ros__parameters:
    dt_ns: 250000
    expect_recorder: true
    lockstep_timeout: 10.0
    mode: lockstep
    scenario_file: /work/main/bags/ch3/.tracking_sync_alpha_0.1.run/scenario.yaml
    steps: 1600
