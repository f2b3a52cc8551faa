# slung compare, seed 0 (the best of the compare's seeds): cost 11.4761 (start 26.1900), 150 iterations, iteration cap (150)
/**/controller:
  ros__parameters:
    mode: smc
    x_lam: 1.4625649965488559
    x_eta: 0.08493135893463893
    x_k: 0.31038531009782844
    y_lam: 1.7473538781642592
    y_eta: 0.025310908553096676
    y_k: 0.3915651006776872
    z_lam: 9.687700468017306
    z_eta: 8.980017608415265
    z_k: 1.0787798328181568
    roll_lam: 5.767806988840534
    roll_eta: 4.961683041619956
    roll_k: 19.074989523491507
    pitch_lam: 4.873198031656192
    pitch_eta: 0.5124977462629067
    pitch_k: 19.034530185540234
    yaw_lam: 10.392507687982068
    yaw_eta: 7.679698501104486
    yaw_k: 0.9174799798182584
    position_boundary: 0.22246557938396508
    attitude_boundary: 0.050829369279580656
