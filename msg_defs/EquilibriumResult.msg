# ~/result  (sensor_msgs/PointCloud2, published RELIABLE, VOLATILE, depth qos_depth)
#
# One result per ~/query (and per ~/query_trajectory, one point per trajectory point);
# header copied from the query; height 1, width n = number of
# CoMs, one point per CoM in query order; little endian; point_step 48 bytes:
#
#   field           offset  datatype         meaning
#   x               0       FLOAT64 (8)      the CoM as queried [m]
#   y               8       FLOAT64 (8)
#   z               16      FLOAT64 (8)
#   equilibrium     24      UINT8   (2)      1: the CoM is in (robust) static equilibrium
#   margin          32      FLOAT64 (8)      signed distance [m] of the CoM's xy to the
#                                            boundary of the (robust) support region,
#                                            + inside; exact for pp/qf, conservative for
#                                            ip/ipr, NaN for lp and for any status but 0
#   status          25      UINT8   (2)      one of the codes below
#   stance_sec      28      UINT32  (6)      header.stamp of the stance (~/contacts) that
#   stance_nanosec  40      UINT32  (6)      was active when the query was handled:
#                                            the stance that answered. 0 0: no stance yet.
#
# The fields are listed in the order x y z equilibrium margin status stance_sec
# stance_nanosec. Every member sits at a multiple of its size, so a C++ reader can
# overlay this plain struct (sizeof == 48, no packing pragma needed):
#   struct Point {
#     double x, y, z;                // 0, 8, 16
#     uint8_t equilibrium, status;   // 24, 25
#     uint8_t pad0[2];               // 26
#     uint32_t stance_sec;           // 28
#     double margin;                 // 32
#     uint32_t stance_nanosec;       // 40
#     uint8_t pad1[4];               // 44
#   };
# is_dense is true when every status is 0.
#
# With the parameter report_force_margin (default false) every point has one more field,
# the others keeping their offsets; point_step 56 (struct Point above, then double
# force_margin at 48):
#   force_margin    48      FLOAT64 (8)      the largest emax [N] (Section V's force-
#                                            tracking error bound) at which the CoM is
#                                            still balanced; < 0: not balanced even at
#                                            emax 0 (-value = the apex shift against the
#                                            normals it would take); +inf: every emax;
#                                            -inf: none; NaN for any status but 0.
#                                            Balanced at the node's emax iff >= emax.
#
# Which stance answered: stances (~/contacts) and queries (~/query) travel on different
# topics, so a query sent right after a new stance may be handled before the node got that
# stance. Compare (stance_sec, stance_nanosec) with the header.stamp of the stance you
# published (or of ~/support_polygon) and ask again if the result is from an older one.
#
# Status codes (equilibrium is 0 and margin NaN unless status is 0):
uint8 STATUS_ANSWERED = 0         # computed on the active stance
uint8 STATUS_INVALID_COM = 1      # this CoM (or, in a trajectory, its acceleration) has a
                                  # NaN or inf coordinate
uint8 STATUS_NO_STANCE = 2        # no stance received yet (logged, at most 1/s)
uint8 STATUS_STANCE_INVALID = 3   # the active stance was refused (reason logged): bad
                                  # quaternion, NaN, wrong frame, qf on non-flat contacts...
uint8 STATUS_FRAME_MISMATCH = 4   # query frame_id differs from the stance's frame_id
                                  # (logged with both frames, at most 1/s)
uint8 STATUS_INTERNAL_ERROR = 5   # numerical failure inside the node (logged)
uint8 STATUS_BATCH_TOO_LARGE = 6  # the query has more than max_batch_size CoMs: nothing
                                  # computed, every point gets this status
uint8 STATUS_ACCELERATION_UNSUPPORTED = 7  # ~/query_trajectory only: this point has a
                                  # non-zero acceleration and the method (ip, ipr, qf)
                                  # answers static equilibrium only; use pp or lp (logged,
                                  # at most 1/s)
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
