"""Install with pip (``pip install -e .``) or with colcon (``colcon build``)."""
from glob import glob

from setuptools import Extension, find_packages, setup

PACKAGE = "robust_equilibrium_ros"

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
    # the C99 kernel (robust_equilibrium_ros/_tracer.c: the exact polygon's tracer;
    # _kernel.c: distances, the node's answer; _stance.c: a stance's set-up;
    # _ipr_kernel.c: IPR's LP (9) and bookkeeping; _margin_kernel.c: the force-margin LP;
    # _force_qp.c: the minimum-norm contact forces' QP):
    # no third-party library, only the compiler and Python headers that pycddlib's build
    # needs anyway
    ext_modules=[Extension(PACKAGE + "._kernel", ["robust_equilibrium_ros/_kernel.c",
                                                  "robust_equilibrium_ros/_tracer.c",
                                                  "robust_equilibrium_ros/_stance.c",
                                                  "robust_equilibrium_ros/_ipr_kernel.c",
                                                  "robust_equilibrium_ros/_margin_kernel.c",
                                                  "robust_equilibrium_ros/_force_qp.c"],
                           depends=["robust_equilibrium_ros/_kernel.h"],
                           extra_compile_args=["-std=c99", "-O3", "-fno-trapping-math", "-Wall",
                                               "-Wextra"])],
    python_requires=">=3.10",
    install_requires=["numpy", "scipy", "pycddlib>=3", "proxsuite", "highspy"],
    zip_safe=False,
    maintainer="robust_equilibrium_ros developers",
    maintainer_email="dev@robust-equilibrium.invalid",
    description="Fast robust static-equilibrium tests for legged robots, as a ROS 2 node.",
    license="BSD-3-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "equilibrium_node = robust_equilibrium_ros.ros.node:main",
            "equilibrium_demo_client = robust_equilibrium_ros.ros.demo_client:main",
            "equilibrium_query = robust_equilibrium_ros.ros.query_tool:main",
        ],
    },
)
