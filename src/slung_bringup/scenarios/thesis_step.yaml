# Our reconstruction of thesis fig. 6.8 (docs/thesis-reference.md, "The thesis_step scenario"):
# drone at rest at (0, 0, 1.1) m ENU with the payload hanging 1.0 m below it; z setpoint 1.3 m
# from t = 0 (the climb); x and y step from 0 to 1.0 m at t = 5 s; 30 s at 1 kHz, lockstep.
name: thesis_step
description: take-off to 1.3 m, then simultaneous 1 m steps in x and y at t = 5 s (thesis fig. 6.8)
duration: 30.0
seed: 0
step_time: 5.0
nodes:
  plant:
    cable_length: 1.0
    drone_mass: 1.1
    payload_mass: 0.175
    initial_drone_position: [0.0, 0.0, 1.1]
  controller:
    mode: io
  mixer: {}
  vlp16: {}
  tracker: {}
  ekf: {}
  trajectory:
    waypoints: [0.0, 0.0, 0.0, 1.3,
                5.0, 1.0, 1.0, 1.3]
