rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 1000000003
  files:
  - duration:
      nanoseconds: 1000000003
    message_count: 13
    path: empty_arrays.mcap
    starting_time:
      nanoseconds_since_epoch: 1773468000000000000
  message_count: 13
  relative_file_paths:
  - empty_arrays.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1773468000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 9
    topic_metadata:
      name: /turnout/geophone/raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: turnout_twin_msgs/msg/SensorBlock
      type_description_hash: 
        RIHS01_da5c78ff169ddc00a83b3e34dea64fbcfd1f4d94275387cff0eef294a9b22d5f
  - message_count: 4
    topic_metadata:
      name: /turnout/profile/scan
      offered_qos_profiles: []
      serialization_format: cdr
      type: turnout_twin_msgs/msg/ProfileScan
      type_description_hash: 
        RIHS01_6e36a9fe6cb016fababb2035654868ea71a4714a3df4795de9073ea41473483e
  version: 9
