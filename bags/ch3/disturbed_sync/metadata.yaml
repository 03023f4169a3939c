rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 7768728995
  starting_time:
    nanoseconds_since_epoch: 1797526437007687818
  message_count: 9618
  topics_with_message_count:
  - topic_metadata:
      name: /agent_1/controller/status
      type: sync_msgs/msg/NodeStatus
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_619bafde47892488ce7e9f4e38e609f3db9b959e668aa04d295bb6362ed8b1e0
    message_count: 4
  - topic_metadata:
      name: /agent_1/desired
      type: sync_msgs/msg/DesiredState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a212716cee60093431317596b9a1d70be3210cbd1102548c58cc90ab8c9c320d
    message_count: 1600
  - topic_metadata:
      name: /agent_2/desired
      type: sync_msgs/msg/DesiredState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a212716cee60093431317596b9a1d70be3210cbd1102548c58cc90ab8c9c320d
    message_count: 1600
  - topic_metadata:
      name: /agent_3/desired
      type: sync_msgs/msg/DesiredState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a212716cee60093431317596b9a1d70be3210cbd1102548c58cc90ab8c9c320d
    message_count: 1600
  - topic_metadata:
      name: /sim/status
      type: sync_msgs/msg/NodeStatus
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_619bafde47892488ce7e9f4e38e609f3db9b959e668aa04d295bb6362ed8b1e0
    message_count: 3
  - topic_metadata:
      name: /ring
      type: sync_msgs/msg/RingStatus
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_d5981f73bd803f8b213501c196a5af609c1d8fcc858d4606713e2ee80e5aa4a2
    message_count: 1
  - topic_metadata:
      name: /planner/status
      type: sync_msgs/msg/NodeStatus
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_619bafde47892488ce7e9f4e38e609f3db9b959e668aa04d295bb6362ed8b1e0
    message_count: 2
  - topic_metadata:
      name: /agent_2/controller/status
      type: sync_msgs/msg/NodeStatus
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_619bafde47892488ce7e9f4e38e609f3db9b959e668aa04d295bb6362ed8b1e0
    message_count: 4
  - topic_metadata:
      name: /agent_3/controller/status
      type: sync_msgs/msg/NodeStatus
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_619bafde47892488ce7e9f4e38e609f3db9b959e668aa04d295bb6362ed8b1e0
    message_count: 4
  - topic_metadata:
      name: /agent_1/sync_error
      type: sync_msgs/msg/SyncError
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_e8d403e4d81a8a443a41ce49c015ab3dde5e2a3b551a96dcc67e5a0ceb484b1a
    message_count: 1600
  - topic_metadata:
      name: /agent_2/sync_error
      type: sync_msgs/msg/SyncError
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_e8d403e4d81a8a443a41ce49c015ab3dde5e2a3b551a96dcc67e5a0ceb484b1a
    message_count: 1600
  - topic_metadata:
      name: /agent_3/sync_error
      type: sync_msgs/msg/SyncError
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_e8d403e4d81a8a443a41ce49c015ab3dde5e2a3b551a96dcc67e5a0ceb484b1a
    message_count: 1600
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - disturbed_sync_0.mcap
  files:
  - path: disturbed_sync_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797526437007687818
    duration:
      nanoseconds: 7768728995
    message_count: 9618
  custom_data: null
  ros_distro: jazzy
