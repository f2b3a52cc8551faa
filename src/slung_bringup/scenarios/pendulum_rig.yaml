# Thesis §4.3.1 (eq. 4.16): the drone carrying the VLP-16 is fixed to the ceiling and a box hangs
# from it on L = 1.71 m (m = 0.65 kg), released from rest at y0 = 0.65 m; 22 s of data.
# No controller: the plant free-runs (the fixed drone ignores throttles), sensors are best effort.
name: pendulum_rig
description: fixed drone, box on 1.71 m released from y0 = 0.65 m, LiDAR tracking (thesis 4.3.1)
duration: 22.0
seed: 0
step_time: 0.0
nodes:
  plant:
    fixed_drone: true
    lockstep: false
    real_time_factor: 2.0
    cable_length: 1.71
    payload_mass: 0.65
    initial_drone_position: [0.0, 0.0, 2.6]
    initial_payload_offset: [0.0, 0.65]
  vlp16:
    lockstep: false
  tracker:
    lockstep: false
  ekf:
    model: pendulum
    lockstep: false
