# slung compare, seed 0 (the best of the compare's seeds): cost 11.4198 (start 26.1900), 185 iterations, best cost changed < 0.001 (relative) over 20 iterations
/**/controller:
  ros__parameters:
    mode: smc
    x_lam: 1.4674974303101487
    x_eta: 0.0739274675628772
    x_k: 0.32064196611163337
    y_lam: 1.7118993208298803
    y_eta: 0.021496942975037375
    y_k: 0.3904723934634395
    z_lam: 9.644599059524898
    z_eta: 9.918095389450965
    z_k: 0.8124434637228395
    roll_lam: 5.388004159978519
    roll_eta: 2.6052302408874755
    roll_k: 19.497773323630017
    pitch_lam: 5.201223073930447
    pitch_eta: 0.1387083673843844
    pitch_k: 19.5736537883975
    yaw_lam: 10.931551876399276
    yaw_eta: 9.391490538971707
    yaw_k: 0.482859360425142
    position_boundary: 0.22275074617552396
    attitude_boundary: 0.050367372456260745
