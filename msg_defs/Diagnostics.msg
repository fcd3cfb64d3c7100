# /diagnostics  (diagnostic_msgs/DiagnosticArray, every diagnostics_period, default 1 s)
#
# One DiagnosticStatus named "robust_equilibrium: equilibrium"; level OK, or WARN when no
# stance has arrived or the active stance was refused (message says why). Values:
#   method, stance_stamp, stance_contacts, cache_entries, cache_size, cache_hits,
#   cache_misses, cache_evictions, build_ms_last, build_ms_max, queries,
#   queries_per_second, points, latency_ms_p50, latency_ms_p99, latency_ms_max (time spent
#   in the node per query over the last 4096 queries), undecodable_queries,
#   undecodable_contacts, points_status_<code>_<name> (result points per status code).
std_msgs/Header header
diagnostic_msgs/DiagnosticStatus[] status
