"""Install with pip (``pip install -e .``) or with colcon (``colcon build``)."""
from glob import glob

from setuptools import Extension, find_packages, setup

PACKAGE = "robust_equilibrium_ros"
#: the _kernel module's C files (each one's job in _kernel.h's header comment)
KERNEL_SOURCES = ("_kernel.c", "_arrays.c", "_tracer.c", "_distances.c", "_stance.c",
                  "_stance_model.c", "_stance_frames.c", "_stance_tables.c",
                  "_dual_simplex.c", "_ipr_kernel.c", "_margin_kernel.c", "_dynamic.c", "_pair_chain.c", "_dynamic_region.c",
                  "_force_qp.c", "_force_check.c", "_force_problem.c")
HEADERS = ("_kernel.h", "_arrays.h", "_distances.h", "_gil.h", "_tolerances.h",
           "_tracer_basis.h", "_tracer_pricing.h", "_force_qp.h", "_lu.h")
CDR_HEADER = "ros/_cdr_bytes.h"  # the ros layer's C readers' little-endian words
C_FLAGS = ["-std=c99", "-O3", "-fno-trapping-math", "-Wall", "-Wextra"]


def _c(name: str) -> str:
    return PACKAGE + "/" + name


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, PACKAGE + ".*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/msg_defs", glob("msg_defs/*.msg")),
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.py")),
    ],
    # the C99 kernel, one file per job (the list in _kernel.h's header comment), and the
    # ros layer's result writer (ros/_result_writer.c: the node's answer, the only C that
    # knows the ROS wire format; it measures with the core's _distances.c): no third-party
    # library, only the compiler and Python headers that pycddlib's build needs anyway
    ext_modules=[Extension(PACKAGE + "._kernel", [_c(name) for name in KERNEL_SOURCES],
                           depends=[_c(name) for name in HEADERS], extra_compile_args=C_FLAGS),
                 Extension(PACKAGE + ".ros._result_writer",
                           [_c("ros/_result_writer.c"), _c("_distances.c"), _c("_arrays.c")],
                           depends=[_c(name) for name in HEADERS] + [_c(CDR_HEADER)],
                           extra_compile_args=C_FLAGS),
                 # the stance message in, its polygon out (ros/_stance_reader.c)
                 Extension(PACKAGE + ".ros._stance_reader",
                           [_c("ros/_stance_reader.c"), _c("_arrays.c")],
                           depends=[_c("_arrays.h"), _c(CDR_HEADER)], extra_compile_args=C_FLAGS),
                 # the CoM trajectories in (ros/_trajectory_reader.c)
                 Extension(PACKAGE + ".ros._trajectory_reader",
                           [_c("ros/_trajectory_reader.c")], depends=[_c(CDR_HEADER)],
                           extra_compile_args=C_FLAGS)],
    python_requires=">=3.10",
    install_requires=["numpy", "scipy", "pycddlib>=3", "proxsuite", "highspy"],
    zip_safe=False,
    maintainer="robust_equilibrium_ros developers",
    maintainer_email="dev@robust-equilibrium.invalid",
    description="Fast robust static-equilibrium tests for legged robots, as a ROS 2 node.",
    license="BSD-3-Clause",
    tests_require=["pytest"],
    entry_points={
        # light entry points: the signal handling is in place before numpy and rclpy
        # load (ros/entry_points.py), then the real main (ros/node.py, query_tool.py, ...)
        "console_scripts": [
            "equilibrium_node = robust_equilibrium_ros.ros.entry_points:node",
            "equilibrium_demo_client = robust_equilibrium_ros.ros.entry_points:demo_client",
            "equilibrium_query = robust_equilibrium_ros.ros.entry_points:query",
        ],
    },
)
