# Internal state of the position + attitude controller (slung_control controller, thesis 6.1.2).
# header.stamp: sim time of the measurement the command was computed from. header.frame_id: map.
std_msgs/Header header

string mode                            # io | fo | smc
bool failsafe                          # true while pose or IMU is stale: level attitude, hover thrust

geometry_msgs/Vector3 position_error   # m, map: setpoint - drone position
geometry_msgs/Vector3 attitude_error   # rad: roll, pitch, yaw (commanded - measured)
geometry_msgs/Vector3 force_command    # N, map: position-loop force
geometry_msgs/Vector3 torque_command   # N m, base_link: tau_x, tau_y, tau_z
float64 thrust_command                 # N, along base_link z

geometry_msgs/Vector3 p_term           # N, position loop proportional part per axis
geometry_msgs/Vector3 i_term           # N, position loop integral part per axis
geometry_msgs/Vector3 d_term           # N, position loop derivative part per axis

bool saturated                         # an output limit was hit this step
bool anti_windup_active                # an integrator was frozen this step

# Modes that fly on the EKF's payload estimate (lqi); zero in the others.
float64 payload_weight                 # 0..1: share of the payload feedback (0 = drone-only control)
float64 estimate_age                   # s: the command's time less the used estimate's stamp; -1: none
uint32 estimate_steps                  # steps flown on a fresh estimate
uint32 estimate_stale_steps            # steps without one (no detection for estimate_timeout)
uint32 estimate_rejected_steps         # steps after the payload update was rejected (NIS gate)
uint32 handovers                       # switches between payload feedback and drone-only control
