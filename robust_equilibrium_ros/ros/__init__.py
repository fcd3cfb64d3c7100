"""The ROS 2 layer: the ``robust_equilibrium`` node on top of the ROS-free core.

Modules: ``params`` (the one parameter table and its validation), ``cdr`` (numpy codec of
the hot messages), ``conversions`` (poses <-> contact frames), ``engine`` (what the node
computes, rclpy-free), ``node`` (the rclpy node and ``main()``), ``markers`` (RViz
markers), ``demo_client`` (an example client), ``query_tool`` (``equilibrium_query``) and
``stance_file`` (its YAML stances); ``result_writer`` (the node's one-call C answer, the
layer's own extension ``_result_writer.c``). The core never imports this package.
"""
