# Straight-line braking, roll zero: from 290 km/h the rider closes the throttle and brakes
# hard; the rear unloads from 650 N to 160 N as the load transfers forward, with engine
# braking through the chain (Fx -30 -> -42 N), then the brake is eased at 125 km/h. No roll,
# no yaw, no lateral force.
#
# The setup: the reference motorcycle as it is. Upright, the tyre keeps its full
# longitudinal slip stiffness (no camber) and the rear's lightest load (160 N) leaves the
# engine-braking force at 0.26 of it: the driveline stays stable throughout (its real part
# is at most -2.03 1/s, at 2.1 s and 255 km/h; bags/README.md has the numbers).
#
# SAE axes, SI units, as braking_turn.yaml. swingarm_angle is left to eq (19) (from fz).
name: straight_braking
description: >-
  Straight-line braking at zero roll: 290 -> 125 km/h in 7 s, the rear unloading from
  650 N to 160 N under engine braking (Fx -30 -> -42 N), then loading again as the brake
  is eased.
seed: 3
start_time_s: 1700000000
duration: 7.0
setup:
  params: reference
# The road: a smooth race circuit's roughness, an ISO 8608 displacement PSD
# Gd(n) = gd_n0 (n / 0.1)^-2 at 1/400 of class A's Gd(n0) (16e-6 m^3), over wavelengths
# 1-6.7 m (at 125-290 km/h, 5-81 Hz of excitation: the driveline's 17-22 Hz inside, the slow
# manoeuvre below), harmonic superposition with its own seed: the driveline rings above
# the sensors' noise all the time (bags/README.md has the levels). Without a road section the
# track is smooth. A drive-torque ripple may be added (docs/sessions.md).
road:
  gd_n0: 4.0e-8     # m^3
  n_min: 0.15       # cycles/m
  n_max: 1.0        # cycles/m
  seed: 13
waypoints:
  # 290 km/h, the throttle just closed, Fz -650 N
  - {time: 0.0, speed: 80.5556, roll: 0.0, fx: -30.0, fy: 0.0, fz: -650.0}
  # 282 km/h, braking hard, engine braking fully on, Fz -420 N
  - {time: 0.8, speed: 78.3333, roll: 0.0, fx: -42.0, fy: 0.0, fz: -420.0}
  # 258 km/h, Fz -190 N
  - {time: 2.0, speed: 71.6667, roll: 0.0, fx: -42.0, fy: 0.0, fz: -190.0}
  # 160 km/h, the lightest rear: Fz -160 N
  - {time: 5.0, speed: 44.4444, roll: 0.0, fx: -42.0, fy: 0.0, fz: -160.0}
  # 135 km/h, the brake eased, Fz -220 N
  - {time: 6.0, speed: 37.5, roll: 0.0, fx: -42.0, fy: 0.0, fz: -220.0}
  # 125 km/h, Fz -400 N, engine braking easing off
  - {time: 7.0, speed: 34.7222, roll: 0.0, fx: -35.0, fy: 0.0, fz: -400.0}
