# slung compare, seed 1 (the best of the compare's seeds): cost 13.0175 (start 30.0788), 90 iterations, best cost changed < 0.001 (relative) over 20 iterations
/**/controller:
  ros__parameters:
    mode: io
    x_kp: 1.6514297963953415
    x_ki: 0.13102491594211838
    x_kd: 4.491938088140262
    x_xi: 1.0
    x_zeta: 1.0
    y_kp: 1.5933864930796238
    y_ki: 0.12880660488268372
    y_kd: 4.121674609774945
    y_xi: 1.0
    y_zeta: 1.0
    z_kp: 105.09717928609513
    z_ki: 3.151164695708461
    z_kd: 16.66435947268176
    z_xi: 1.0
    z_zeta: 1.0
    roll_kp: 4.041983728634801
    roll_kd: 1.4712853214024464
    roll_zeta: 1.0
    pitch_kp: 4.688396994709398
    pitch_kd: 1.4882613613832454
    pitch_zeta: 1.0
    yaw_kp: 1.985910338946029
    yaw_kd: 0.2825542352901167
    yaw_zeta: 1.0
