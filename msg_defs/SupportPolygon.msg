# ~/support_polygon  (geometry_msgs/PolygonStamped, published RELIABLE + TRANSIENT_LOCAL)
#
# The (robust) support region of the active stance: the CoM xy positions in static
# equilibrium. Published on every stance and on every model change (parameter set), and
# again, at most every polygon_update_period, when queries refine it (ip/ipr learn it
# incrementally, so it grows; it is always inside the true region).
#
# header.stamp     the stamp of the stance it belongs to (from ~/contacts).
# header.frame_id  the stance's frame.
# polygon.points   vertices counter-clockwise [m], z = height of the lowest contact point
#                  (for RViz only). Empty: no CoM position allows equilibrium.
#                  An unbounded region (rare) is published as its finite vertices.
# Not published for method lp (it keeps no region).
std_msgs/Header header
geometry_msgs/Polygon polygon
