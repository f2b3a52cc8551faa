# Lift-off from the ground: the drone hovers 0.5 m up, the payload rests on the ground 0.3 m
# beside the point below it (cable 1 m, so the cable is slack), then the drone climbs to 2 m.
# The payload stays put until the cable tightens, is jerked off the ground and ends hanging
# L below the drone.
name: liftoff
description: payload resting beside the drone on a slack cable; climb from 0.5 m to 2 m
duration: 12.0
seed: 0
step_time: 1.0
nodes:
  plant:
    cable_length: 1.0
    initial_drone_position: [0.0, 0.0, 0.5]
    initial_payload_offset: [0.3, 0.0]
  controller:
    mode: io
  mixer: {}
  vlp16: {}
  tracker: {}
  ekf: {}
  trajectory:
    waypoints: [0.0, 0.0, 0.0, 0.5,
                1.0, 0.0, 0.0, 2.0]
