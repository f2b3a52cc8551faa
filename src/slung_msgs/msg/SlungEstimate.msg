# EKF estimate of drone and payload (slung_estimation ekf, thesis 4.2, eq. 4.28).
# header.stamp: sim time the estimate refers to. header.frame_id: map.
std_msgs/Header header

# [xd yd zd xp yp vxd vyd vzd vxp vyp]: m and m/s in map (thesis eq. 4.28 order).
float64[10] state
float64[100] covariance               # row-major 10x10, units of state^2

geometry_msgs/Vector3 payload_relative   # m, payload - drone, map-aligned axes
float64[9] payload_relative_covariance   # m^2, row-major 3x3

float64 nis                           # normalized innovation squared of the last accepted update
uint32 pose_updates_accepted
uint32 pose_updates_rejected
uint32 payload_updates_accepted
uint32 payload_updates_rejected
uint32 late_measurements              # measurements older than the filter time, dropped
uint32 resets                         # filter re-initializations after divergence
string cable_model                    # the model the filter ran: taut | slack | resting (ground)
uint32 model_errors                   # filter steps its model could not evaluate (then restarted)

# The augmented filter's estimate of the external forces it does not model (the wind's drag) [N]
# in map: on the drone x y z, on the payload x y; has_disturbance false (zeros) for the 10-state
# filter. (A fixed array: an empty trailing sequence serializes with padding rosbags refuses.)
bool has_disturbance
float64[5] disturbance
