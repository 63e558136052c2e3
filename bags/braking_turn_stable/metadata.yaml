rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    chatter_monitor.setup: "session: braking_turn_stable\nmanoeuvre: {name: braking_turn,
      file: config/manoeuvres/braking_turn.yaml, sha256: ab5380a3a1e41ecdf4de8b4aa5118af6667b9743acc54336efb65fcfad4f300c,\n\
      \  description: 'Straight under engine braking (268 -> 264 km/h, rear unloading
      from 600 N), turn-in (roll\n    0 -> 8 deg), the reference braking region (260
      -> 220 km/h, roll 8 -> 26 deg, Fz -136 -> -132 N, Fx\n    -36 N) over 5.5 s,
      then 4 s of the corner at 220 km/h and 26 deg.'}\nparameters:\n  file: reference\n\
      \  sha256: bdd9dd03acab3f224dd02745296a044d7a0ada2868e86b39ceeedf90c5335b5a\n\
      \  changes: {c_s: 1000.0}\nseed: 1\nstart_time_ns: 1700000000000000000\nduration_s:
      11.5\nwaypoint_times_s: [0.0, 1.2, 2.0, 2.55, 3.1, 3.65, 4.2, 4.75, 5.3, 5.85,
      6.4, 6.95, 7.5, 11.5]\nroad: {gd_n0: 4.0e-08, n0: 0.1, waviness: 2.0, n_min:
      0.15, n_max: 1.0, seed: 11, harmonics: 1000, method: 'harmonic\n    superposition,
      log-spaced bands, ISO 8608:2016'}\nprediction:\n  unstable: false\n  onset:
      null\n  unstable_intervals_s: []\n  max_real_part_per_s: -0.549\n  time_of_max_s:
      7.6\n  frequency_range_hz: [18.736, 18.799]\n  waypoint_real_part_per_s: [-12.0869,
      -6.4923, -1.5992, -1.3489, -1.2851, -1.2109, -1.1279, -1.038, -0.9429,\n   \
      \ -0.8445, -0.7449, -0.6458, -0.5533, -0.549]\nsimulation: {model: 'nonlinear
      eqs (1)-(3), unilateral tyre contact; inputs: the moving equilibrium of\n  \
      \  the path (waypoints linear in time, corners rounded over 0.2 s) on a 10 ms
      grid; the road''s elevation\n    under the contact point in eq (6), a function
      of the distance the frame''s speed covers', integrator: 'scipy\n    solve_ivp
      RK45, rtol 1e-8, atol 1e-10, max_step 1 ms, 0.5 s segments'}\ntopics:\n  speed:\n\
      \    topic: /vehicle/speed\n    type: geometry_msgs/msg/TwistStamped\n    rate_hz:
      100.0\n    latency_s: 0.005\n    noise:\n      speed: {noise_sd: 0.05, resolution:
      0.01}\n  imu:\n    topic: /vehicle/imu\n    type: sensor_msgs/msg/Imu\n    rate_hz:
      200.0\n    latency_s: 0.002\n    noise:\n      roll: {noise_sd: 0.005, resolution:
      0.0001}\n      roll_rate: {noise_sd: 0.002, resolution: 0.0001}\n      yaw_rate:
      {noise_sd: 0.002, resolution: 0.0001}\n      acceleration: {noise_sd: 0.05,
      resolution: 0.005}\n  suspension:\n    topic: /rear_suspension/joint_states\n\
      \    type: sensor_msgs/msg/JointState\n    rate_hz: 500.0\n    latency_s: 0.001\n\
      \    noise:\n      swingarm_angle: {noise_sd: 2.0e-05, resolution: 2.0e-05}\n\
      \      swingarm_rate: {noise_sd: 0.005, resolution: 0.0001}\n      wheel_angle:
      {noise_sd: 0.0, resolution: 0.0015339807878856412}\n      wheel_speed: {noise_sd:
      0.02, resolution: 0.01}\n  wrench:\n    topic: /rear_tyre/wrench\n    type:
      geometry_msgs/msg/WrenchStamped\n    rate_hz: 500.0\n    latency_s: 0.001\n\
      \    noise:\n      fx: {noise_sd: 2.0, resolution: 0.1}\n      fy: {noise_sd:
      2.0, resolution: 0.1}\n      fz: {noise_sd: 2.0, resolution: 0.1}\n  ground_truth_state:
      {topic: /ground_truth/joint_states, type: sensor_msgs/msg/JointState, rate_hz:
      500.0,\n    latency_s: 0.0}\n  ground_truth_operating_point: {topic: /ground_truth/operating_point,
      type: std_msgs/msg/Float64MultiArray,\n    rate_hz: 50.0, latency_s: 0.0, fields:
      'speed,roll,swingarm_angle,fx,fy,fz,yaw_rate', convention: 'SAE\n      (x forward,
      y right, z down), SI'}\n  setup: {topic: /session/setup, type: std_msgs/msg/String,
      messages: 1}\nframes: REP-103 (x forward, y left, z up) on the sensor topics;
      SAE on /ground_truth/operating_point;\n  the paper's alpha, theta, phi on /ground_truth/joint_states\n\
      software: {chatter_monitor: 0.1.0, rosbags: 0.11.9}\n"
  duration:
    nanoseconds: 11505000000
  files:
  - duration:
      nanoseconds: 11505000000
    message_count: 21282
    path: braking_turn_stable.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 21282
  relative_file_paths:
  - braking_turn_stable.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1151
    topic_metadata:
      name: /vehicle/speed
      offered_qos_profiles: ''
      serialization_format: cdr
      type: geometry_msgs/msg/TwistStamped
      type_description_hash: 
        RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64
  - message_count: 2301
    topic_metadata:
      name: /vehicle/imu
      offered_qos_profiles: ''
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 5751
    topic_metadata:
      name: /rear_suspension/joint_states
      offered_qos_profiles: ''
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 5751
    topic_metadata:
      name: /rear_tyre/wrench
      offered_qos_profiles: ''
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  - message_count: 5751
    topic_metadata:
      name: /ground_truth/joint_states
      offered_qos_profiles: ''
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 576
    topic_metadata:
      name: /ground_truth/operating_point
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/Float64MultiArray
      type_description_hash: 
        RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f
  - message_count: 1
    topic_metadata:
      name: /session/setup
      offered_qos_profiles: ''
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  version: 8
