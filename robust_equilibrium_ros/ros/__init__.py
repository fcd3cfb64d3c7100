"""The ROS 2 layer: the ``robust_equilibrium`` node on top of the ROS-free core.

Modules: ``params`` (parameter table and validation), ``cdr`` (numpy codec of the hot
messages), ``conversions`` (poses <-> contact frames), ``engine`` (what the node computes,
rclpy-free), ``node`` (the rclpy node and ``main()``), ``demo_client`` (an example client).
The core never imports this package.
"""
