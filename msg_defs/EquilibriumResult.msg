# ~/result  (sensor_msgs/PointCloud2, published RELIABLE, VOLATILE, depth qos_depth)
#
# One result per ~/query; header copied from the query; height 1, width n = number of
# CoMs, one point per CoM in query order; little endian; point_step 40 bytes:
#
#   field        offset  datatype         meaning
#   x            0       FLOAT64 (8)      the CoM as queried [m]
#   y            8       FLOAT64 (8)
#   z            16      FLOAT64 (8)
#   equilibrium  24      UINT8   (2)      1: the CoM is in (robust) static equilibrium
#   margin       32      FLOAT64 (8)      signed distance [m] of the CoM's xy to the
#                                         boundary of the (robust) support region, + inside;
#                                         exact for pp/qf, conservative for ip/ipr,
#                                         NaN for lp and for any status other than 0
#   status       25      UINT8   (2)      one of the codes below
#
# The fields are listed in the order x y z equilibrium margin status. Bytes 26..31 are
# padding so that a C++ reader can overlay
#   struct Point { double x, y, z; uint8_t equilibrium, status; uint8_t pad[6]; double margin; };
# is_dense is true when every status is 0.
#
# Status codes (equilibrium is 0 and margin NaN unless status is 0):
uint8 STATUS_ANSWERED = 0        # computed on the active stance
uint8 STATUS_INVALID_COM = 1     # this CoM has a NaN or inf coordinate
uint8 STATUS_NO_STANCE = 2       # no stance received yet
uint8 STATUS_STANCE_INVALID = 3  # the active stance was refused (reason logged): bad
                                 # quaternion, NaN, wrong frame, qf on non-flat contacts...
uint8 STATUS_FRAME_MISMATCH = 4  # query frame_id differs from the stance's frame_id
uint8 STATUS_INTERNAL_ERROR = 5  # numerical failure (logged), or the query exceeds
                                 # max_batch_size (nothing computed)
#
# The message on the wire is a plain sensor_msgs/PointCloud2:
std_msgs/Header header
uint32 height
uint32 width
sensor_msgs/PointField[] fields
bool is_bigendian
uint32 point_step
uint32 row_step
uint8[] data
bool is_dense
