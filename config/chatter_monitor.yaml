# chatter_monitor_node's parameters (ROS 2 parameter file). The offline tools
# (chatter_analyze BAG) read this same file, so live and offline cannot drift apart.
# Every parameter, its range and meaning: docs/node.md.
/**:
  ros__parameters:
    motorcycle_params: ""  # motorcycle parameter file (YAML); empty: the bundled reference set
    rate_hz: 50.0  # analysis cycles per second
    diagnostics_period: 1.0  # seconds between /diagnostics messages (and at once on a level change)
    hardware_id: "rear_driveline"  # hardware_id of the diagnostic status
    qos:
      reliability: "best_effort"  # input QoS reliability: best_effort (sensor data) or reliable
      depth: 100  # input QoS history depth (keep last): holds the samples that arrive while a cycle runs (100: 1 kHz inputs lose none)
    executor: "auto"  # auto (the EventsExecutor if it runs callbacks here, else single-threaded), events or single_threaded
    inputs:
      speed:
        topic: "/vehicle/speed"  # topic of the speed input
        type: "geometry_msgs/msg/TwistStamped"  # message type of the speed input (see msg_adapters)
        timeout: 0.5  # the speed input is STALE when older than this (s)
      roll:
        topic: "/vehicle/imu"  # topic of the roll input
        type: "sensor_msgs/msg/Imu"  # message type of the roll input (see msg_adapters)
        timeout: 0.5  # the roll input is STALE when older than this (s)
      suspension:
        topic: "/rear_suspension/joint_states"  # topic of the suspension input
        type: "sensor_msgs/msg/JointState"  # message type of the suspension input (see msg_adapters)
        timeout: 0.5  # the suspension input is STALE when older than this (s)
        joint: "swingarm"  # JointState joint whose position is the swingarm angle
        offset: 0.0  # added to the measured angle to give the paper's alpha (rad)
        sign: 1.0  # multiplies the measured angle (+1 or -1) before the offset
      tyre_force:
        topic: "/rear_tyre/wrench"  # topic of the tyre_force input
        type: "geometry_msgs/msg/WrenchStamped"  # message type of the tyre_force input (see msg_adapters)
        timeout: 0.5  # the tyre_force input is STALE when older than this (s)
      wheel_speed:
        topic: ""  # topic of the wheel_speed input (empty: not used)
        type: "sensor_msgs/msg/JointState"  # message type of the wheel_speed input (see msg_adapters)
        timeout: 0.5  # the wheel_speed input is STALE when older than this (s)
        joint: "rear_wheel"  # JointState joint whose velocity is the rear wheel's spin (rad/s)
    estimator:
      cutoff_hz: 2.0  # corner of each low-pass section that keeps the slow part (Hz)
      order: 4  # number of low-pass sections
      quasistatic_horizon: 0.5  # time over which the operating point must stay nearly constant (s)
      quasistatic_tolerance: 0.2  # largest relative change over the horizon still quasistatic
    analysis:
      risk_every: 10  # cycles between refreshes of the risk's standard deviation
      speed_min: 5.0  # lowest speed of the critical-speed search (m/s)
      speed_max: 150.0  # highest speed of the critical-speed search (m/s)
    risk:
      input_sd:
        speed: 0.1  # standard uncertainty of the speed the operating point takes (m/s; GPS and wheel-speed fusion); 0: left out of the risk
        roll: 0.01  # standard uncertainty of the roll the operating point takes (rad; the IMU's attitude filter in a lean); 0: left out of the risk
        swingarm_angle: 0.0035  # standard uncertainty of the swingarm_angle the operating point takes (rad; the shock potentiometer's calibration through the linkage); 0: left out of the risk
        fx: 2.0  # standard uncertainty of the fx the operating point takes (N; the strain-gauged axle's zero drift); 0: left out of the risk
        fy: 2.0  # standard uncertainty of the fy the operating point takes (N; the strain-gauged axle's zero drift); 0: left out of the risk
        fz: 2.0  # standard uncertainty of the fz the operating point takes (N; the strain-gauged axle's zero drift); 0: left out of the risk
    thresholds:
      warn_speed_margin: 10.0  # WARN below this speed margin (m/s)
      warn_damping_ratio: 0.005  # WARN below this driveline damping ratio
      warn_chatter_risk: 0.2  # WARN above this chatter risk (probability)
      error_real_part: 0.0  # ERROR above this driveline real part (1/s)
      hysteresis_speed_margin: 2.0  # band that clears a speed-margin WARN (m/s)
      hysteresis_damping_ratio: 0.001  # band that clears a damping WARN
      hysteresis_chatter_risk: 0.05  # band that clears a risk WARN
      hysteresis_real_part: 0.05  # band that clears an ERROR (1/s)
