# Plant ground truth (slung_sim plant). Frames: map is ENU (z up), base_link is FLU.
# header.stamp: sim time at which this state was valid. header.frame_id: map.
std_msgs/Header header

geometry_msgs/Point drone_position            # m, map
geometry_msgs/Vector3 drone_velocity          # m/s, map
geometry_msgs/Quaternion drone_orientation    # rotation base_link -> map
geometry_msgs/Vector3 drone_angular_velocity  # rad/s, body rates in base_link
geometry_msgs/Vector3 drone_acceleration      # m/s^2, map (translational, from the dynamics)

geometry_msgs/Point payload_position          # m, map
geometry_msgs/Vector3 payload_velocity        # m/s, map

float64 cable_tension   # N, tension the rigid cable must carry; < 0 means it would push
float64 swing_angle     # rad, angle between the cable and the world -z axis (0 = hanging)
bool cable_slack        # true when cable_tension < 0: the rigid-cable model is invalid now
uint32 cable_slack_count  # number of steps flagged slack since the start of the run
float64[4] throttle     # u1..u4 applied during the step that ends at header.stamp, in [0, 1]
