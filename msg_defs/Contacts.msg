# ~/contacts  (geometry_msgs/PoseArray, subscribed RELIABLE, VOLATILE or TRANSIENT_LOCAL)
#
# The stance: one pose per contact point. The latest message wins; every query after it
# is answered on it. Any reliable publisher is received. Publish it TRANSIENT_LOCAL (like
# /tf_static) so that a restarted node gets the current stance again; a VOLATILE
# publisher's stance is received while both run. (The node subscribes volatile, plus
# transient local while a transient-local publisher is up, so that neither side sees an
# incompatible QoS; it drops the second copy of a transient-local sample. The same
# message repeated is logged at debug level only.) A BEST_EFFORT publisher does not
# match: the node logs that the reliability policy is incompatible.
#
# header.stamp     identifies the stance: the support polygon and every result point
#                  (stance_sec, stance_nanosec) carry the same stamp. Give each new stance
#                  a new stamp.
# header.frame_id  a gravity-aligned frame, z up, gravity along -z. Must equal the
#                  parameter frame_id unless that is "" (else: stance invalid, status 3).
# poses[i].position     contact point p_i [m].
# poses[i].orientation  contact frame: its z axis is the normal n_i (pointing into the
#                       robot), its x axis the first tangent t1 of the friction pyramid.
#                       Normalized on receipt; a zero or NaN quaternion makes the stance
#                       invalid (status 3, reason logged).
# Friction, mass and gravity are parameters (friction_coefficient, mass, gravity).
std_msgs/Header header
geometry_msgs/Pose[] poses
