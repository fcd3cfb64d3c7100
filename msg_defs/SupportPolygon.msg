# ~/support_polygon  (geometry_msgs/PolygonStamped, published RELIABLE + TRANSIENT_LOCAL)
#
# The (robust) support region of the active stance: the CoM xy positions in static
# equilibrium. Published on every stance and on every model change (parameter set), and
# again, at most every polygon_update_period, when queries refine it (ip/ipr learn it
# incrementally, so it grows; it is always inside the true region). It is never stale:
# every stance the node receives replaces the previous stance's polygon.
#
# header.stamp     the stamp of the stance it belongs to (from ~/contacts).
# header.frame_id  the stance's frame.
# polygon.points   vertices counter-clockwise [m], z = height of the lowest contact point
#                  (for RViz only). An unbounded region (rare) is published as its finite
#                  vertices.
# Empty polygon.points mean one of three things; /diagnostics' key "support_polygon" (and
# the ~/markers note) says which:
#   - no CoM position allows equilibrium on this stance ("exact", "inner approximation");
#   - the stance was refused: queries on it get status 3 or 5 ("empty: stance ... refused");
#   - the method keeps no polygon: lp ("empty: method lp keeps no polygon").
std_msgs/Header header
geometry_msgs/Polygon polygon
