# slung compare, seed 0 (the best of the compare's seeds): cost 12.4958 (start 26.1900), 60 iterations, iteration cap (60)
/**/controller:
  ros__parameters:
    mode: smc
    x_lam: 1.6795224397296165
    x_eta: 0.1126772808952243
    x_k: 0.31237294480205424
    y_lam: 1.7977974053618844
    y_eta: 0.025269522997158927
    y_k: 0.3651208287081815
    z_lam: 8.48824267584823
    z_eta: 7.598667073842156
    z_k: 1.532577908143812
    roll_lam: 6.683469183414874
    roll_eta: 16.344457509226075
    roll_k: 19.602333801854687
    pitch_lam: 4.3853404377581375
    pitch_eta: 6.973818359901605
    pitch_k: 13.208648717549858
    yaw_lam: 9.555634344701682
    yaw_eta: 6.128148709160947
    yaw_k: 0.6442639069341394
    position_boundary: 0.17427286762642485
    attitude_boundary: 0.07594783590262846
