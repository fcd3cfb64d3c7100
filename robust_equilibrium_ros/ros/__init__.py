"""The ROS 2 layer: the ``robust_equilibrium`` node on top of the ROS-free core.

Modules: ``params`` (the one parameter table and its validation, plain data),
``param_descriptors`` (the same as rclpy declares it), ``cdr`` (numpy codec of the hot
messages), ``conversions`` (poses <-> contact frames), ``engine`` (what the node computes,
rclpy-free), ``result_writer`` (the node's one-call C answer, the layer's own extension
``_result_writer.c``), ``node`` (the rclpy node and ``main()``), ``contacts_input`` (its
stance subscriptions), ``qos`` and ``executors`` (QoS profiles, executor and spin loop,
shared by the node and its clients), ``markers`` (RViz markers), ``client`` (the client
side: the client class, status names, the result table; what tools import instead of
``node``), ``demo_client`` (an example client), ``query_tool`` (``equilibrium_query``),
``stance_file`` and ``trajectory_file`` (its YAML inputs), ``entry_points`` (the console
scripts' light entry points: signal handling before the heavy imports). The core never
imports this package.
"""

#: the node's default name (its topics are ``/robust_equilibrium/...``)
NODE_NAME = "robust_equilibrium"
