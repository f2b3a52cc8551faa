# How far the EKF (slung_estimation ekf) has got: every measurement stamped up to header.stamp is
# processed and its estimates are published. A controller that flies on the estimate in lockstep
# waits for this word instead of for an estimate that may never come (no filter yet, a restart).
# header.stamp: sim time processed through. header.frame_id: map.
std_msgs/Header header

uint32 estimates                      # SlungEstimate messages published before this word
uint32 grounds                        # GroundEstimate messages published before this word
