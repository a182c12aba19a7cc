rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 30016767691
  starting_time:
    nanoseconds_since_epoch: 1797347729565838388
  message_count: 1502
  topics_with_message_count:
  - topic_metadata:
      name: /tetrabot_demo/joy
      type: sensor_msgs/msg/Joy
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
      type_description_hash: RIHS01_0d356c79cad3401e35ffeb75a96a96e08be3ef896b8b83841d73e890989372c5
    message_count: 1502
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - demo_joy_0.mcap
  files:
  - path: demo_joy_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797347729565838388
    duration:
      nanoseconds: 30016767691
    message_count: 1502
  custom_data: null
  ros_distro: jazzy
