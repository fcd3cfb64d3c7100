# ~/query  (geometry_msgs/PoseArray, subscribed RELIABLE, VOLATILE, depth qos_depth)
#
# A batch of CoM positions to test on the active stance. Exactly one ~/result answers
# each query, in the order the queries arrive; a query is never dropped by the node.
#
# header            copied verbatim into the result: use a unique stamp per query to
#                   match results to queries.
# header.frame_id   must equal the active stance's frame_id (else status 4 on every point).
# poses[i].position CoM c_i [m]; z is copied to the result but does not change the answer
#                   (static equilibrium does not depend on the CoM height).
# poses[i].orientation  ignored.
# More than max_batch_size poses: every point gets status 6, nothing is computed.
std_msgs/Header header
geometry_msgs/Pose[] poses
