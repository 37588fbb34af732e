rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 900000000
  files:
  - duration:
      nanoseconds: 900000000
    message_count: 21
    path: unknown_type.mcap
    starting_time:
      nanoseconds_since_epoch: 1773468000000000000
  message_count: 21
  relative_file_paths:
  - unknown_type.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1773468000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 10
    topic_metadata:
      name: /turnout/geophone/raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: turnout_twin_msgs/msg/SensorBlock
      type_description_hash: 
        RIHS01_da5c78ff169ddc00a83b3e34dea64fbcfd1f4d94275387cff0eef294a9b22d5f
  - message_count: 3
    topic_metadata:
      name: /turnout/acme/foo
      offered_qos_profiles: []
      serialization_format: cdr
      type: acme_msgs/msg/Foo
      type_description_hash: 
        RIHS01_d3093a521c93636ad88205bfec4f90e852b831911c748f936b8178d3842e7879
  - message_count: 2
    topic_metadata:
      name: /turnout/acme/bar
      offered_qos_profiles: []
      serialization_format: cdr
      type: acme_msgs/msg/Bar
      type_description_hash: 
        RIHS01_0000000000000000000000000000000000000000000000000000000000000000
  - message_count: 2
    topic_metadata:
      name: /turnout/acme/baz
      offered_qos_profiles: []
      serialization_format: cdr
      type: acme_msgs/msg/Baz
      type_description_hash: 
        RIHS01_0000000000000000000000000000000000000000000000000000000000000000
  - message_count: 2
    topic_metadata:
      name: /turnout/acme/evil
      offered_qos_profiles: []
      serialization_format: cdr
      type: acme_msgs/msg/Evil
      type_description_hash: 
        RIHS01_0000000000000000000000000000000000000000000000000000000000000000
  - message_count: 2
    topic_metadata:
      name: /turnout/accelerometer/raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  version: 9
