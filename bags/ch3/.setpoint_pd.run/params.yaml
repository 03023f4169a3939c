/agent_1/controller:
  ros__parameters:
    closed: true
    dt_ns: 250000
    expect_recorder: true
    fault_policy: hold
    index: 1
    k_d: 1.114
    k_p: 2069.0
    law: pd
    lockstep_timeout: 10.0
    mode: lockstep
    n: 3
    n_dof: 1
    stale_after_steps: 10
    use_sim_time: true
/agent_2/controller:
  ros__parameters:
    closed: true
    dt_ns: 250000
    expect_recorder: true
    fault_policy: hold
    index: 2
    k_d: 1.114
    k_p: 2069.0
    law: pd
    lockstep_timeout: 10.0
    mode: lockstep
    n: 3
    n_dof: 1
    stale_after_steps: 10
    use_sim_time: true
/agent_3/controller:
  ros__parameters:
    closed: true
    dt_ns: 250000
    expect_recorder: true
    fault_policy: hold
    index: 3
    k_d: 1.114
    k_p: 2069.0
    law: pd
    lockstep_timeout: 10.0
    mode: lockstep
    n: 3
    n_dof: 1
    stale_after_steps: 10
    use_sim_time: true
/planner:
  ros__parameters:
    closed: true
    dt_ns: 250000
    expect_recorder: true
    mode: lockstep
    n: 3
    scenario_file: /work/main/bags/ch3/.setpoint_pd.run/scenario.yaml
    start_positions:
    - 0.0
    - 0.0
    - 0.0
    steps: 2400
    use_sim_time: true
/sim:
  ros__parameters:
    dt_ns: 250000
    expect_recorder: true
    lockstep_timeout: 10.0
    mode: lockstep
    scenario_file: /work/main/bags/ch3/.setpoint_pd.run/scenario.yaml
    steps: 2400
