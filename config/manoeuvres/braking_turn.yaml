# Braking into a corner (paper section 3.2, the reference braking region): a short straight
# under engine braking with a loaded rear, then the turn-in while roll builds from 0 to 8 deg
# and the rear unloads to the region's start, the region itself (260 -> 220 km/h, roll
# 8 -> 26 deg, swingarm 14.3 -> 10.6 deg, Fz -136 -> -132 N, engine braking Fx -36 N, its
# 11 points 0.55 s apart: config/reference_braking_region.yaml), then 4 s of the corner held at
# the region's end (220 km/h, 26 deg).
#
# The setup: the reference motorcycle with its rear damper softened to c_s = 250 N m s/rad
# (reference 505: a soft clicker or hot oil). That makes the driveline unstable from the
# turn-in on, its growth rate rising along the region as roll grows (bags/README.md has the
# numbers), enough for chatter to build up within the region and the corner. The reference
# set itself crosses only in the region's middle, its growth too slow to show chatter in a
# few seconds. `make bags` also rides it with c_s = 1000 (--change c_s=1000): stable
# throughout, the driveline still near 19 Hz. (Raising k_c stabilises too, but moves the
# driveline out of the 17-22 Hz chatter band.)
#
# SAE axes (x forward, y right, z down), SI units: speed m/s, angles rad, forces N (fz < 0
# under load, fx < 0 braking). fx is the engine-braking force the chain carries; it sets the
# chain's stretch (eq (20)). Between waypoints everything changes linearly in time (the
# corners of that path rounded over 0.2 s).
name: braking_turn
description: >-
  Straight under engine braking (268 -> 264 km/h, rear unloading from 600 N), turn-in
  (roll 0 -> 8 deg), the reference braking region (260 -> 220 km/h, roll 8 -> 26 deg,
  Fz -136 -> -132 N, Fx -36 N) over 5.5 s, then 4 s of the corner at 220 km/h and 26 deg.
seed: 1
start_time_s: 1700000000
duration: 11.5
setup:
  params: reference
  changes: {c_s: 250.0}
# The road: a smooth race circuit's roughness, an ISO 8608 displacement PSD
# Gd(n) = gd_n0 (n / 0.1)^-2 at 1/400 of class A's Gd(n0) (16e-6 m^3), over wavelengths
# 1-6.7 m (at 220-268 km/h, 9-74 Hz of excitation: the driveline's 17-22 Hz inside, the slow
# manoeuvre below), harmonic superposition with its own seed: the driveline rings above
# the sensors' noise all the time (bags/README.md has the levels). Without a road section the
# track is smooth. A drive-torque ripple may be added (docs/sessions.md).
road:
  gd_n0: 4.0e-8     # m^3
  n_min: 0.15       # cycles/m
  n_max: 1.0        # cycles/m
  seed: 11
waypoints:
  # straight: the throttle closed, hard braking starts, 268 km/h, swingarm 13.0 deg, Fz -600 N
  - {time: 0.0, speed: 74.4444, roll: 0.0, swingarm_angle: 0.226893, fx: -36.0, fy: 0.0, fz: -600.0}
  # 264 km/h, still upright, swingarm 13.8 deg, the rear unloading: Fz -330 N
  - {time: 1.2, speed: 73.3333, roll: 0.0, swingarm_angle: 0.240855, fx: -36.0, fy: 0.0, fz: -330.0}
  # region   0 %: 260 km/h, roll 8.0 deg, swingarm 14.30 deg, Fz -136.0 N
  - {time: 2.0, speed: 72.2222, roll: 0.139626, swingarm_angle: 0.249582, fx: -36.0, fy: 19.114, fz: -136.0}
  # region  10 %: 256 km/h, roll 9.8 deg, swingarm 13.93 deg, Fz -135.6 N
  - {time: 2.55, speed: 71.1111, roll: 0.171042, swingarm_angle: 0.243124, fx: -36.0, fy: 23.422, fz: -135.6}
  # region  20 %: 252 km/h, roll 11.6 deg, swingarm 13.56 deg, Fz -135.2 N
  - {time: 3.1, speed: 70.0, roll: 0.202458, swingarm_angle: 0.236667, fx: -36.0, fy: 27.753, fz: -135.2}
  # region  30 %: 248 km/h, roll 13.4 deg, swingarm 13.19 deg, Fz -134.8 N
  - {time: 3.65, speed: 68.8889, roll: 0.233874, swingarm_angle: 0.230209, fx: -36.0, fy: 32.114, fz: -134.8}
  # region  40 %: 244 km/h, roll 15.2 deg, swingarm 12.82 deg, Fz -134.4 N
  - {time: 4.2, speed: 67.7778, roll: 0.26529, swingarm_angle: 0.223751, fx: -36.0, fy: 36.516, fz: -134.4}
  # region  50 %: 240 km/h, roll 17.0 deg, swingarm 12.45 deg, Fz -134.0 N
  - {time: 4.75, speed: 66.6667, roll: 0.296706, swingarm_angle: 0.217293, fx: -36.0, fy: 40.968, fz: -134.0}
  # region  60 %: 236 km/h, roll 18.8 deg, swingarm 12.08 deg, Fz -133.6 N
  - {time: 5.3, speed: 65.5556, roll: 0.328122, swingarm_angle: 0.210836, fx: -36.0, fy: 45.481, fz: -133.6}
  # region  70 %: 232 km/h, roll 20.6 deg, swingarm 11.71 deg, Fz -133.2 N
  - {time: 5.85, speed: 64.4444, roll: 0.359538, swingarm_angle: 0.204378, fx: -36.0, fy: 50.067, fz: -133.2}
  # region  80 %: 228 km/h, roll 22.4 deg, swingarm 11.34 deg, Fz -132.8 N
  - {time: 6.4, speed: 63.3333, roll: 0.390954, swingarm_angle: 0.19792, fx: -36.0, fy: 54.736, fz: -132.8}
  # region  90 %: 224 km/h, roll 24.2 deg, swingarm 10.97 deg, Fz -132.4 N
  - {time: 6.95, speed: 62.2222, roll: 0.42237, swingarm_angle: 0.191463, fx: -36.0, fy: 59.503, fz: -132.4}
  # region 100 %: 220 km/h, roll 26.0 deg, swingarm 10.60 deg, Fz -132.0 N
  - {time: 7.5, speed: 61.1111, roll: 0.453786, swingarm_angle: 0.185005, fx: -36.0, fy: 64.381, fz: -132.0}
  # the corner, held at the region's end for 4 s
  - {time: 11.5, speed: 61.1111, roll: 0.453786, swingarm_angle: 0.185005, fx: -36.0, fy: 64.381, fz: -132.0}
# The sensor models (these are the defaults, written out): rate, latency from the sample
# instant (the header stamp) to the bag's log time, and per quantity the Gaussian noise's
# standard deviation and the quantisation step, in the quantity's SI unit.
sensors:
  speed:        # /vehicle/speed: GPS and wheel-speed fusion
    rate_hz: 100
    latency_s: 0.005
    speed: {noise_sd: 0.05, resolution: 0.01}
  imu:          # /vehicle/imu: MEMS IMU with an attitude filter
    rate_hz: 200
    latency_s: 0.002
    roll: {noise_sd: 0.005, resolution: 1.0e-4}
    roll_rate: {noise_sd: 0.002, resolution: 1.0e-4}
    yaw_rate: {noise_sd: 0.002, resolution: 1.0e-4}
    acceleration: {noise_sd: 0.05, resolution: 0.005}
  suspension:   # /rear_suspension/joint_states: shock potentiometer, rear wheel encoder
    rate_hz: 500
    latency_s: 0.001
    swingarm_angle: {noise_sd: 2.0e-5, resolution: 2.0e-5}
    swingarm_rate: {noise_sd: 0.005, resolution: 1.0e-4}
    wheel_angle: {noise_sd: 0.0, resolution: 1.5339807878856412e-3}  # 2 pi / 4096
    wheel_speed: {noise_sd: 0.02, resolution: 0.01}
  wrench:       # /rear_tyre/wrench: strain-gauged rear axle
    rate_hz: 500
    latency_s: 0.001
    fx: {noise_sd: 2.0, resolution: 0.1}
    fy: {noise_sd: 2.0, resolution: 0.1}
    fz: {noise_sd: 2.0, resolution: 0.1}
  ground_truth: {state_rate_hz: 500, operating_point_rate_hz: 50}
