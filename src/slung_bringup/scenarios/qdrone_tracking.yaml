# Thesis §4.3.2 (eq. 4.27): the QDrone carries the payload (M 1.101 kg, m 0.174 kg, L 1.1 m) from
# hover at 1.4 m (thesis: zd0 = -1.4 m, z down), moves in x, then in y, then in both; the LiDAR
# tracks the payload and (with the EKF) estimates it.
name: qdrone_tracking
description: QDrone with payload on 1.1 m moves in x, then y, then both (thesis 4.3.2)
duration: 40.0
seed: 0
step_time: 25.0
nodes:
  plant:
    cable_length: 1.1
    drone_mass: 1.101
    payload_mass: 0.174
    initial_drone_position: [0.0, 0.0, 1.4]
  controller:
    mode: io
  mixer: {}
  vlp16: {}
  tracker: {}
  ekf: {}
  trajectory:
    waypoints: [0.0, 0.0, 0.0, 1.4,
                5.0, 0.5, 0.0, 1.4,
                15.0, 0.5, 0.5, 1.4,
                25.0, 0.0, 0.0, 1.4]
