# Payload centroid from one LiDAR scan (slung_lidar tracker, thesis 4.1.2).
# header.stamp: scan time (sim time of the sweep's reference instant). header.frame_id: base_link.
std_msgs/Header header
builtin_interfaces/Time scan_start      # the sweep's start (the cloud's stamp): the next sweep's
                                        # detection is stamped no earlier than this + one period

uint8 STATUS_OK = 0
uint8 STATUS_EMPTY_CLOUD = 1          # no points at all
uint8 STATUS_MALFORMED_CLOUD = 2      # missing x/y/z fields, wrong point_step, truncated data
uint8 STATUS_NON_FINITE = 3           # NaN or inf points (rejected points counted, frame kept if enough remain)
uint8 STATUS_TOO_FEW_POINTS = 4       # fewer payload points than the tracker's minimum
uint8 STATUS_OUT_OF_FAN = 5           # payload outside the beam fan (elevation beyond +-15 deg)
uint8 STATUS_BLIND_ZONE = 6           # payload closer than the sensor's minimum range
uint8 STATUS_NO_CLUSTER = 7           # clustering found no plausible payload cluster

geometry_msgs/Point centroid          # m, base_link; meaningless when valid is false
float64[9] covariance                 # m^2, row-major 3x3 covariance of the centroid
uint32 num_points                     # points in the chosen payload cluster
uint32 num_clusters                   # k used by k-means
bool valid
uint8 status                          # one of STATUS_*
string detail                         # human-readable reason when not valid

# The ground below the payload from the scan's other returns (slung_lidar tracker, the survey's
# altimeter): a local quadratic fitted, with outlier rejection, to the returns within
# ground_radius of the payload's vertical (of the drone's when no payload was found); base_link.
bool ground_valid
geometry_msgs/Point ground_point      # m, base_link: the fitted ground below the payload
geometry_msgs/Vector3 ground_normal   # unit, base_link, upward (towards the drone)
float64 ground_sigma                  # m, 1σ of ground_point.z
uint32 ground_points                  # returns the fit kept
