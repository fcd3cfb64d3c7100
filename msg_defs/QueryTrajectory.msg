# ~/query_trajectory  (trajectory_msgs/MultiDOFJointTrajectory, subscribed RELIABLE,
#                      VOLATILE, depth qos_depth)
#
# A CoM trajectory to check for dynamic equilibrium (Newton-Euler with zero angular-
# momentum rate: sum f = m (a - g), sum p x f = c x m (a - g), the stance's cones,
# generators and emax). Answered on ~/result exactly like a ~/query: one result, header
# copied, one point per trajectory point in order, x y z = the CoM, the answering stance's
# stamp in every point (EquilibriumResult.msg).
#
# header            copied verbatim into the result; header.frame_id must equal the
#                   active stance's frame_id (else status 4 on every point).
# joint_names       ignored (e.g. ["com"]).
# points[i].transforms[0].translation    the CoM c_i [m] (rotation ignored); a point
#                   without transforms gets status 1.
# points[i].accelerations[0].linear      the CoM acceleration a_i [m/s^2] (angular
#                   ignored); a point without accelerations has a_i = 0 (static).
# points[i].velocities, time_from_start  ignored (zero angular-momentum rate: only a
#                   counts).
# margin (result)   the signed distance [m], in the horizontal plane at the CoM's height,
#                   to the set of CoM positions at that height that balance a_i; with
#                   a_i = 0 it is the static margin of a ~/query.
# Status per point: 1 for a NaN/inf CoM or acceleration (or |a| beyond 10^4 m/s^2), the
# others answered; 6 on every point over max_batch_size; 7 for a non-zero acceleration when
# the method answers static equilibrium only (ip, ipr, qf: a warning, at most 1/s, names
# pp and lp; zero accelerations are answered statically).
std_msgs/Header header
string[] joint_names
trajectory_msgs/MultiDOFJointTrajectoryPoint[] points
