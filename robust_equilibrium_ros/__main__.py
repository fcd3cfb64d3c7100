"""``python -m robust_equilibrium_ros``: run the equilibrium node (same as ``equilibrium_node``).

Arguments are passed on to ROS, e.g.
``python -m robust_equilibrium_ros --ros-args --params-file config/params.yaml``.
"""
import sys

from .ros.node import main

sys.exit(main())
