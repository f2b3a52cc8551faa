# A ground-penetrating-radar survey, what the system is for (thesis §1): the radar must fly less
# than a metre above the ground, and its position from the tracker + EKF georeferences its data.
# A lawnmower pattern of three 6 m lines 1 m apart at about 0.5 m/s (setpoints every second
# 0.5 m apart), the drone at 1.6 m so that the payload's box hangs about 0.45 m above the ground.
# Outdoors the model is never exact (payload mass, damping, wind): the EKF flies its outdoor
# preset (docs/estimation.md).
name: gpr_survey
description: lawnmower survey, three 6 m lines 1 m apart, payload about 0.5 m above the ground
duration: 50.0
seed: 0
step_time: 4.0
nodes:
  plant:
    cable_length: 1.0
    initial_drone_position: [0.0, 0.0, 1.6]
  controller:
    mode: io
  mixer: {}
  vlp16: {}
  tracker: {}
  ekf:
    preset: outdoor
  trajectory:
    waypoints: [
                0.0, 0.00, 0.00, 1.60,
                5.0, 0.50, 0.00, 1.60,
                6.0, 1.00, 0.00, 1.60,
                7.0, 1.50, 0.00, 1.60,
                8.0, 2.00, 0.00, 1.60,
                9.0, 2.50, 0.00, 1.60,
                10.0, 3.00, 0.00, 1.60,
                11.0, 3.50, 0.00, 1.60,
                12.0, 4.00, 0.00, 1.60,
                13.0, 4.50, 0.00, 1.60,
                14.0, 5.00, 0.00, 1.60,
                15.0, 5.50, 0.00, 1.60,
                16.0, 6.00, 0.00, 1.60,
                17.0, 6.00, 0.50, 1.60,
                18.0, 6.00, 1.00, 1.60,
                19.0, 5.50, 1.00, 1.60,
                20.0, 5.00, 1.00, 1.60,
                21.0, 4.50, 1.00, 1.60,
                22.0, 4.00, 1.00, 1.60,
                23.0, 3.50, 1.00, 1.60,
                24.0, 3.00, 1.00, 1.60,
                25.0, 2.50, 1.00, 1.60,
                26.0, 2.00, 1.00, 1.60,
                27.0, 1.50, 1.00, 1.60,
                28.0, 1.00, 1.00, 1.60,
                29.0, 0.50, 1.00, 1.60,
                30.0, 0.00, 1.00, 1.60,
                31.0, 0.00, 1.50, 1.60,
                32.0, 0.00, 2.00, 1.60,
                33.0, 0.50, 2.00, 1.60,
                34.0, 1.00, 2.00, 1.60,
                35.0, 1.50, 2.00, 1.60,
                36.0, 2.00, 2.00, 1.60,
                37.0, 2.50, 2.00, 1.60,
                38.0, 3.00, 2.00, 1.60,
                39.0, 3.50, 2.00, 1.60,
                40.0, 4.00, 2.00, 1.60,
                41.0, 4.50, 2.00, 1.60,
                42.0, 5.00, 2.00, 1.60,
                43.0, 5.50, 2.00, 1.60,
                44.0, 6.00, 2.00, 1.60
    ]
