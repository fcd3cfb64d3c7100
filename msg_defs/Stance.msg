# ~/stance  (geometry_msgs/PoseArray, published RELIABLE, TRANSIENT_LOCAL, depth 1)
#
# The stance the node answers on: the very message it took from ~/contacts (same bytes:
# header and poses as received, not normalized), republished whenever the active stance
# changes (a new message on ~/contacts that is not a copy or a repetition of the active
# one). Transient local: a client that joins later (equilibrium_query --plot, RViz, a
# logger) gets the current stance at once, whoever published it.
#
# header.stamp     the stance's stamp, as in every result point (stance_sec,
#                  stance_nanosec) and on ~/support_polygon.
# header.frame_id  the stance's frame, as received.
# poses[]          the contact poses as received (see Contacts.msg). A stance the node
#                  refused is republished too: results then carry status 3 or 5.
std_msgs/Header header
geometry_msgs/Pose[] poses
