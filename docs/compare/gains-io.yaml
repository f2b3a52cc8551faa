# slung compare, seed 1 (the best of the compare's seeds): cost 14.1716 (start 30.0788), 60 iterations, iteration cap (60)
/**/controller:
  ros__parameters:
    mode: io
    x_kp: 1.6014060388117097
    x_ki: 0.1332265040560089
    x_kd: 4.477334727413922
    x_xi: 1.0
    x_zeta: 1.0
    y_kp: 1.5950104769291082
    y_ki: 0.12201583366608855
    y_kd: 4.106459123251945
    y_xi: 1.0
    y_zeta: 1.0
    z_kp: 106.25939463742225
    z_ki: 2.8738277973844593
    z_kd: 16.636425609562345
    z_xi: 1.0
    z_zeta: 1.0
    roll_kp: 4.009739567758328
    roll_kd: 1.4671424809727838
    roll_zeta: 1.0
    pitch_kp: 4.730637259353752
    pitch_kd: 1.1435873683620628
    pitch_zeta: 1.0
    yaw_kp: 1.9401812947186363
    yaw_kd: 0.2541482274395072
    yaw_zeta: 1.0
