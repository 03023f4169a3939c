/agent_1/controller:
  ros__parameters:
    expect_recorder: true
    index: 1
    spec_file: /work/main/bags/ch3/.disturbed_pd.run/run_spec.json
    status_file: /work/main/bags/ch3/.disturbed_pd.run/status/agent_1.controller.yaml
    use_sim_time: true
/agent_2/controller:
  ros__parameters:
    expect_recorder: true
    index: 2
    spec_file: /work/main/bags/ch3/.disturbed_pd.run/run_spec.json
    status_file: /work/main/bags/ch3/.disturbed_pd.run/status/agent_2.controller.yaml
    use_sim_time: true
/agent_3/controller:
  ros__parameters:
    expect_recorder: true
    index: 3
    spec_file: /work/main/bags/ch3/.disturbed_pd.run/run_spec.json
    status_file: /work/main/bags/ch3/.disturbed_pd.run/status/agent_3.controller.yaml
    use_sim_time: true
/planner:
  ros__parameters:
    abandoned_file: /work/main/bags/ch3/.disturbed_pd.run/abandoned.yaml
    expect_recorder: true
    spec_file: /work/main/bags/ch3/.disturbed_pd.run/run_spec.json
    status_file: /work/main/bags/ch3/.disturbed_pd.run/status/planner.yaml
    use_sim_time: true
/sim:
  ros__parameters:
    expect_recorder: true
    spec_file: /work/main/bags/ch3/.disturbed_pd.run/run_spec.json
    status_file: /work/main/bags/ch3/.disturbed_pd.run/status/sim.yaml
