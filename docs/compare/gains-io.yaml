# slung compare --seed 0: cost 15.7779 (start 30.0828), 30 iterations, iteration cap (30)
/**/controller:
  ros__parameters:
    mode: io
    x_kp: 1.303793016179243
    x_ki: 0.12632825035910614
    x_kd: 4.143194637286784
    x_xi: 1.0
    x_zeta: 1.0
    y_kp: 1.976019857194798
    y_ki: 0.116396618045756
    y_kd: 5.316573906629042
    y_xi: 1.0
    y_zeta: 1.0
    z_kp: 147.46830335295903
    z_ki: 24.282609250598732
    z_kd: 21.620390371120948
    z_xi: 1.0
    z_zeta: 1.0
    roll_kp: 4.895116558038511
    roll_kd: 0.9389636013862582
    roll_zeta: 1.0
    pitch_kp: 4.960316718119932
    pitch_kd: 0.411405873744786
    pitch_zeta: 1.0
    yaw_kp: 1.7485205564404886
    yaw_kd: 0.5825395389546959
    yaw_zeta: 1.0
