rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 21618034000000
  files:
  - duration:
      nanoseconds: 21618034000000
    message_count: 499
    path: demo_uk_site.mcap
    starting_time:
      nanoseconds_since_epoch: 1457935200000000000
  message_count: 499
  relative_file_paths:
  - demo_uk_site.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1457935200000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 70
    topic_metadata:
      name: /turnout/profile/scan
      offered_qos_profiles: []
      serialization_format: cdr
      type: turnout_twin_msgs/msg/ProfileScan
      type_description_hash: 
        RIHS01_6e36a9fe6cb016fababb2035654868ea71a4714a3df4795de9073ea41473483e
  - message_count: 429
    topic_metadata:
      name: /turnout/geophone/raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: turnout_twin_msgs/msg/SensorBlock
      type_description_hash: 
        RIHS01_da5c78ff169ddc00a83b3e34dea64fbcfd1f4d94275387cff0eef294a9b22d5f
  version: 9
