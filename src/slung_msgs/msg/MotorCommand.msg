# Motor throttles for the Quanser QDrone (thesis eq. 6.37-6.38), mixer -> plant.
# header.stamp: sim time of the plant state this command was computed for (lockstep key).
# header.frame_id: base_link.
std_msgs/Header header

# u1..u4 in the QDrone motor order, dimensionless in [0, 1]; motor i thrust = Kf * u_i (Kf: parameter kf).
float64[4] throttle

# True when the mixer clipped at least one throttle to [0, 1].
bool saturated
