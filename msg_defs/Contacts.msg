# ~/contacts  (geometry_msgs/PoseArray, subscribed RELIABLE + TRANSIENT_LOCAL)
#
# The stance: one pose per contact point. The latest message wins; every query after it
# is answered on it. Publish it with TRANSIENT_LOCAL durability (like /tf_static) so that
# a restarted node gets the current stance again; a VOLATILE publisher does not match
# (the node logs "QoS is incompatible").
#
# header.stamp     identifies the stance: the support polygon carries the same stamp.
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
