- name: /clock
  type: rosgraph_msgs/msg/Clock
- name: /ring
  type: sync_msgs/msg/RingStatus
- name: /sim/status
  type: sync_msgs/msg/NodeStatus
- name: /planner/status
  type: sync_msgs/msg/NodeStatus
- name: /agent_1/controller/status
  type: sync_msgs/msg/NodeStatus
- name: /agent_2/controller/status
  type: sync_msgs/msg/NodeStatus
- name: /agent_3/controller/status
  type: sync_msgs/msg/NodeStatus
- name: /agent_1/state
  type: sensor_msgs/msg/JointState
- name: /agent_1/command
  type: sensor_msgs/msg/JointState
- name: /agent_1/desired
  type: sync_msgs/msg/DesiredState
- name: /agent_1/sync_error
  type: sync_msgs/msg/SyncError
- name: /agent_2/state
  type: sensor_msgs/msg/JointState
- name: /agent_2/command
  type: sensor_msgs/msg/JointState
- name: /agent_2/desired
  type: sync_msgs/msg/DesiredState
- name: /agent_2/sync_error
  type: sync_msgs/msg/SyncError
- name: /agent_3/state
  type: sensor_msgs/msg/JointState
- name: /agent_3/command
  type: sensor_msgs/msg/JointState
- name: /agent_3/desired
  type: sync_msgs/msg/DesiredState
- name: /agent_3/sync_error
  type: sync_msgs/msg/SyncError
