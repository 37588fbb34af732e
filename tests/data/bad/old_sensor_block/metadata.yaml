rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 200000000
  files:
  - duration:
      nanoseconds: 200000000
    message_count: 3
    path: old_sensor_block.mcap
    starting_time:
      nanoseconds_since_epoch: 1773468000000000000
  message_count: 3
  relative_file_paths:
  - old_sensor_block.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1773468000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 3
    topic_metadata:
      name: /turnout/geophone/raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: turnout_twin_msgs/msg/SensorBlock
      type_description_hash: 
        RIHS01_0000000000000000000000000000000000000000000000000000000000000000
  version: 9
