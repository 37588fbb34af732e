rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 1900000000
  files:
  - duration:
      nanoseconds: 1900000000
    message_count: 20
    path: sqlite_truncated.db3
    starting_time:
      nanoseconds_since_epoch: 1773468000000000000
  message_count: 20
  relative_file_paths:
  - sqlite_truncated.db3
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1773468000000000000
  storage_identifier: sqlite3
  topics_with_message_count:
  - message_count: 20
    topic_metadata:
      name: /turnout/geophone/raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: turnout_twin_msgs/msg/SensorBlock
      type_description_hash: 
        RIHS01_da5c78ff169ddc00a83b3e34dea64fbcfd1f4d94275387cff0eef294a9b22d5f
  version: 9
