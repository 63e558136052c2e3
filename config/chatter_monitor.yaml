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
    observed_mode:
      window_s: 4.0  # sliding window the observed driveline mode is fitted over (s)
      band_min_hz: 17.0  # lowest damped frequency the driveline mode is looked for at (Hz)
      band_max_hz: 22.0  # highest damped frequency the driveline mode is looked for at (Hz)
      update_hz: 5.0  # refits per second, at instants k / update_hz of the stamps' clock (a cycle between them reuses the last fit)
      channels: "wheel_speed,swingarm_angle,fz"  # comma-separated estimator channels the mode is fitted to, the first required (the ringing amplitude is in its unit)
      sample_hz: 100.0  # rate the channels are averaged down to before the fit (Hz)
      ar_order: 12  # order of the multichannel autoregressive model (lags of 1 / sample_hz)
      min_fill: 0.95  # part of the window every channel's samples must cover
      max_gap_s: 0.05  # longest run without samples in a channel bridged by interpolation (s)
      arrival_margin_s: 0.02  # the window ends this long before the update instant, so that its samples have arrived (s; more than the inputs' latency)
    estimator:
      filter: chebyshev2  # the low-pass that keeps the slow part: chebyshev2 (inverse Chebyshev: flat passband, at least stopband_db from cutoff_hz on) or butterworth
      cutoff_hz: 17.0  # chebyshev2: the stopband's lower edge; butterworth: the -3 dB corner (Hz)
      order: 5  # the low-pass's order (order // 2 second-order sections, one first-order section more if odd)
      stopband_db: 62.0  # chebyshev2: the rejection from cutoff_hz on (dB)
      quasistatic_horizon: 0.5  # time over which the operating point must stay nearly constant (s)
      quasistatic_tolerance: 0.2  # largest relative change over the horizon still quasistatic
      settle_time: 0.0  # a gap longer than this in an input restarts its filters, and the cycles are settling for as long after (s); 0: from cutoff and order
    analysis:
      risk_every: 10  # cycles between refreshes of the risk's standard deviation
      speed_min: 5.0  # lowest speed of the critical-speed search (m/s)
      speed_max: 150.0  # highest speed of the critical-speed search (m/s)
    limits:
      hampel_window: 9  # samples of the robust gate's trailing window, the one judged included (a burst of fewer than half of it is replaced by its median)
      hampel_threshold: 6.0  # robust standard deviations (1.4826 MAD, at least the quantity's spread_floor) from the window's median beyond which a sample is wild
      faulty_after: 20  # messages in a row rejected by the limits after which the input is reported faulty (ERROR)
      speed:
        min: -5.0  # lowest plausible speed (m/s, SAE)
        max: 120.0  # highest plausible speed (m/s, SAE)
        max_rate: 1000.0  # largest credible change of speed between samples (m/s/s; spread_floor more is allowed for noise)
        spread_floor: 0.3  # smallest spread of speed the robust gate assumes (m/s): above its noise and quantisation step
      roll:
        min: -1.3  # lowest plausible roll (rad, SAE)
        max: 1.3  # highest plausible roll (rad, SAE)
        max_rate: 30.0  # largest credible change of roll between samples (rad/s; spread_floor more is allowed for noise)
        spread_floor: 0.02  # smallest spread of roll the robust gate assumes (rad): above its noise and quantisation step
      yaw_rate:
        min: -10.0  # lowest plausible yaw_rate (rad/s, SAE)
        max: 10.0  # highest plausible yaw_rate (rad/s, SAE)
        max_rate: 100.0  # largest credible change of yaw_rate between samples (rad/s/s; spread_floor more is allowed for noise)
        spread_floor: 0.05  # smallest spread of yaw_rate the robust gate assumes (rad/s): above its noise and quantisation step
      swingarm_angle:
        min: -0.8  # lowest plausible swingarm_angle (rad, SAE)
        max: 0.8  # highest plausible swingarm_angle (rad, SAE)
        max_rate: 20.0  # largest credible change of swingarm_angle between samples (rad/s; spread_floor more is allowed for noise)
        spread_floor: 0.01  # smallest spread of swingarm_angle the robust gate assumes (rad): above its noise and quantisation step
      fx:
        min: -20000.0  # lowest plausible fx (N, SAE)
        max: 20000.0  # highest plausible fx (N, SAE)
        max_rate: 2000000.0  # largest credible change of fx between samples (N/s; spread_floor more is allowed for noise)
        spread_floor: 100.0  # smallest spread of fx the robust gate assumes (N): above its noise and quantisation step
      fy:
        min: -20000.0  # lowest plausible fy (N, SAE)
        max: 20000.0  # highest plausible fy (N, SAE)
        max_rate: 2000000.0  # largest credible change of fy between samples (N/s; spread_floor more is allowed for noise)
        spread_floor: 100.0  # smallest spread of fy the robust gate assumes (N): above its noise and quantisation step
      fz:
        min: -20000.0  # lowest plausible fz (N, SAE)
        max: 1000.0  # highest plausible fz (N, SAE)
        max_rate: 2000000.0  # largest credible change of fz between samples (N/s; spread_floor more is allowed for noise)
        spread_floor: 100.0  # smallest spread of fz the robust gate assumes (N): above its noise and quantisation step
      wheel_speed:
        min: -50.0  # lowest plausible wheel_speed (rad/s, SAE)
        max: 500.0  # highest plausible wheel_speed (rad/s, SAE)
        max_rate: 5000.0  # largest credible change of wheel_speed between samples (rad/s/s; spread_floor more is allowed for noise)
        spread_floor: 2.0  # smallest spread of wheel_speed the robust gate assumes (rad/s): above its noise and quantisation step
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
      observed_growth_sigma: 3.0  # ERROR chatter observed when the observed damping ratio is this many of its standard errors below zero
      hysteresis_observed_growth_sigma: 1.0  # the growth ERROR holds until the damping ratio is this many standard errors less below zero
      observed_chatter_amplitude: 0.5  # ERROR chatter observed when the driveline rings above this with a negative damping ratio, held while it rings above it (rad/s of wheel speed)
      hysteresis_observed_amplitude: 0.1  # band below the chatter amplitude that ends the hold (rad/s)
      observed_damping_warn: 0.005  # WARN below this observed damping ratio
      hysteresis_observed_damping: 0.001  # band that clears an observed-damping WARN, the trend's too
      observed_trend_window_s: 4.0  # the usable observed estimates of the last so many seconds make the damping trend (s)
      observed_trend_horizon_s: 2.0  # WARN when the observed damping trend reaches zero within this (s)
      disagreement_sigma: 4.0  # WARN model disagrees with the data when the model's driveline real part or frequency is more than this many observed standard errors off
      hysteresis_disagreement_sigma: 1.0  # the disagreement ends when back within this many standard errors less
      disagreement_s: 1.0  # for longer than this (s) before the disagreement WARN
