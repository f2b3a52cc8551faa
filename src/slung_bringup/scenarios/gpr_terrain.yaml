# A GPR survey planned by slung survey plan (docs/survey.md): the base scenario's nodes
# and the plan (survey:), which slung run expands into the lawnmower's setpoints; a
# setpoint's z is the antenna's height above the ground.
# Planned by: slung survey plan --rect 0,0,6,2 --spacing 1 --speed 1 --antenna-height 0.5 --out src/slung_bringup/scenarios/gpr_terrain.yaml
name: gpr_terrain
description: 'GPR survey: 2 lines 1.0 m apart at 1.0 m/s, antenna 0.5 m above the ground (slung survey
  plan)'
seed: 0
nodes:
  plant:
    cable_length: 1.0
    ground_slope: [0.1, 0.0]
    ground_mounds: [3.0, 0.5, 0.3, 1.0]
    # outdoors: RTK GNSS and the IMU, no motion capture (docs/outdoor.md), in a light breeze
    # of 2 m/s from the south-west with Dryden gusts of sigma 0.5 m/s; pressure drag from the
    # bodies' areas: the box's 0.2 x 0.15 m face at C_d 1.05, a quadrotor frame's 0.05 m^2
    sensing: outdoor
    wind_mean: [1.41, 1.41, 0.0]
    wind_sigma_horizontal: 0.5
    wind_payload_drag_area: 0.0315
    wind_drone_drag_area: 0.05
  # the payload on its line in wind: the LQI on the EKF's payload and its forces
  controller: {mode: lqi, height_reference: ground}
  mixer: {}
  vlp16: {}
  tracker: {}
  ekf: {preset: outdoor}
  trajectory: {}
survey:
  area:
  - [0.0, 0.0]
  - [6.0, 0.0]
  - [6.0, 2.0]
  - [0.0, 2.0]
  spacing: 1.0
  speed: 1.0
  antenna_height: 0.5
subsurface:
  layers:
  - {permittivity: 7.0, conductivity: 0.005}
  pipes:
  - {x: 2.0, y: 1.0, depth: 0.4, radius: 0.05, heading: 90.0, material: metal}
  - {x: 4.5, y: 1.0, depth: 1.0, radius: 0.08, heading: 90.0, material: pvc_water}
