# The ground under the payload, from the VLP-16's returns that are not the payload
# (slung_estimation ekf): the tracker's fit taken to map with the EKF's estimate and the IMU's
# attitude at the scan. What terrain following flies on and the survey's traces carry.
# header.stamp: the scan's (its detection's). header.frame_id: map.
std_msgs/Header header

geometry_msgs/Point point             # m, map: the payload's estimated x, y and the ground's height there
float64 height_sigma                  # m, 1σ of point.z (the fit, the drone's height, the slope times
                                      # the payload's horizontal uncertainty)
geometry_msgs/Vector3 normal          # unit, map, upward: the local slope is (-nx/nz, -ny/nz)
float64 antenna_height                # m, the payload's bottom above the ground
float64 antenna_height_sigma          # m, 1σ (the drone's height cancels)
uint32 points                         # returns the fit kept
