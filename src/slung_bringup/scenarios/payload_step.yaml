# thesis_step flown by the payload LQI (controller mode lqi) on the EKF's estimate: the same
# take-off and the simultaneous 1 m steps in x and y at t = 5 s. The EKF's lag is cut to 30 ms
# (it must stay below the controller's estimate_delay less a pose period, or the controller would
# wait on estimates the EKF holds back).
name: payload_step
description: thesis_step flown by the payload LQI on the EKF's estimate (1 m steps in x and y)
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
    mode: lqi
  mixer: {}
  vlp16: {}
  tracker: {}
  ekf:
    lag: 0.03
  trajectory:
    waypoints: [0.0, 0.0, 0.0, 1.3,
                5.0, 1.0, 1.0, 1.3]
