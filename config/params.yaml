# Parameters of the robust_equilibrium node (robust_equilibrium_ros/ros/params.py has the
# same table, with ranges; a test keeps the two in sync). Load with
#   equilibrium_node --ros-args --params-file config/params.yaml
# Keyed "/**" so that it applies to the node under any name and namespace
# (-r __ns:=/robot1, -r __node:=balance). Set at run time with
# `ros2 param set /robust_equilibrium <name> <value>`; a bad value is refused with a reason
# (and logged by the node) and nothing changes. "read-only" ones are fixed at start-up.
/**:
  ros__parameters:
    # Equilibrium test: pp (polytope projection, exact polygon), ipr (incremental
    # projection revisited, paper Sec. III), ip, qf (quasi-flat contacts only, needs
    # force_error_bound 0), lp (one LP per CoM, keeps no polygon).
    method: pp
    # How pp computes its exact polygon: trace (boundary tracing) or cdd (the paper's
    # double description).
    pp_projection: trace
    # Coulomb friction coefficient mu of every contact [-], > 0 and <= 10.
    friction_coefficient: 0.3
    # Generators of each linearized friction cone, 3..64 (8 = the paper's default).
    generators_per_contact: 8
    # Friction cones: inner (pyramid inscribed in the true cone, never optimistic), outer
    # (circumscribed), or certified (pp only: answers for the true circular cones, a
    # rejected CoM that is in equilibrium lies within cone_tolerance of the boundary).
    cone_linearization: inner
    # certified only: the guaranteed distance [m] to the true-cone region, > 0 and <= 1.
    cone_tolerance: 0.001
    # Robot mass m [kg], > 0 and <= 1e5.
    mass: 54.0
    # Force-tracking error bound emax [N] of the robust test (paper Sec. V), 0..1e6;
    # 0 = plain equilibrium.
    force_error_bound: 0.0
    # Gravity magnitude [m/s^2], > 0 and <= 100; gravity acts along -z of frame_id.
    gravity: 9.81
    # Gravity-aligned (z up) frame the contacts must be expressed in; "" accepts any frame.
    # Queries must be in the frame of the active stance (else status 4).
    frame_id: world
    # Largest CoM batch computed, 1..1e7; a larger query gets status 6 on every point.
    max_batch_size: 10000
    # Models kept in the cache (one per stance content and model settings), LRU evicted;
    # 1..1e5.
    cache_size: 32
    # read-only. History depth of ~/contacts, ~/query, ~/query_trajectory and ~/result
    # (reliable), 1..1e5. At 1 kHz a depth of 1000 absorbs a 1 s stall without losing a query; a
    # new stance's model build or first ip/ipr query measured up to ~0.25 s on a loaded
    # machine (benchmarks/results/node_latency.md). The client's query publisher needs the
    # same depth.
    qos_depth: 1000
    # Minimum time [s] between republications of a support polygon that queries refined
    # (ip/ipr learn it incrementally), 0..3600; 0 = publish only when the stance or model
    # changes.
    polygon_update_period: 0.1
    # Add a force_margin float64 field [N] to every result point: the largest emax at which
    # that CoM is still balanced (negative: not even at emax 0; NaN: the point has no
    # answer). The other fields keep their offsets. Costs ~1-10 us per CoM (one small LP).
    report_force_margin: false
    # Publish ~/markers (visualization_msgs/MarkerArray) for RViz: the polygon and the last
    # query's CoMs coloured by verdict and margin, at most 10 Hz.
    markers: false
    # read-only. rclpy executor: single_threaded or events (rclpy.experimental).
    executor: events
    # read-only. Period [s] of the /diagnostics status, 0.01..3600.
    diagnostics_period: 1.0
