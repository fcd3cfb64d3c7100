# /diagnostics  (diagnostic_msgs/DiagnosticArray, every diagnostics_period, default 1 s)
#
# One DiagnosticStatus named "robust_equilibrium: equilibrium"; level OK, or WARN when no
# stance has arrived, the active stance was refused, or a certified model did not reach
# cone_tolerance (message says why; "keeps no support polygon" for lp). Values:
#   method, stance_stamp, stance_contacts, support_polygon (what ~/support_polygon holds:
#   "exact", "inner approximation, refined by queries", "empty: stance ... refused (...)",
#   "empty: method lp keeps no polygon", "none: no stance yet"), cache_entries,
#   cache_size, cache_hits, cache_misses, cache_evictions, build_ms_last, build_ms_max,
#   queries, queries_per_second, points, latency_ms_p50, latency_ms_p99, latency_ms_max
#   (time spent in the node per query over the last 4096 queries), undecodable_queries,
#   undecodable_trajectories, undecodable_contacts (messages on ~/query,
#   ~/query_trajectory, ~/contacts that could not be read), contacts_twins_dropped (second copies of transient-local
#   stances), contacts_repeats_dropped (the active stance's message again),
#   points_status_<code>_<name> (result points per status code), and the
#   active model's counters as model_<name>: model_lps, model_checks, model_coms_checked,
#   model_build_seconds, model_revision, and those a method adds (pp: e.g. model_pivots,
#   model_generators_used, model_bound_achieved, model_tolerance_met).
std_msgs/Header header
diagnostic_msgs/DiagnosticStatus[] status
