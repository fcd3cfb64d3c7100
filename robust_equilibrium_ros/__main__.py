"""``python -m robust_equilibrium_ros``: run the equilibrium node (same as ``equilibrium_node``).

Arguments are passed on to ROS, e.g.
``python -m robust_equilibrium_ros --ros-args --params-file config/params.yaml``.
Ctrl-C and SIGTERM exit cleanly, also during start-up (ros/entry_points.py).
"""
import sys

from .ros.entry_points import node

sys.exit(node())
