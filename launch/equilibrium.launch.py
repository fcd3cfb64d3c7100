"""Start the robust_equilibrium node (for a full ROS 2 Jazzy install).

    ros2 launch robust_equilibrium_ros equilibrium.launch.py
    ros2 launch robust_equilibrium_ros equilibrium.launch.py namespace:=robot1
    ros2 launch robust_equilibrium_ros equilibrium.launch.py \\
        params_file:=/path/to/my_params.yaml node_name:=balance

Arguments:
    params_file  the node's parameters (default: the installed config/params.yaml; its
                 keys sit under ``/**``, so they apply under any namespace and name).
    namespace    the node's namespace (default: none); its topics become
                 /<namespace>/<node_name>/contacts, ...
    node_name    the node's name (default: robust_equilibrium).

The same as ``ros2 run robust_equilibrium_ros equilibrium_node --ros-args --params-file
FILE -r __ns:=/NS -r __node:=NAME``.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

PACKAGE = "robust_equilibrium_ros"


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([FindPackageShare(PACKAGE), "config",
                                                "params.yaml"]),
            description="YAML file with the node's parameters (keys under /**)"),
        DeclareLaunchArgument(
            "namespace", default_value="",
            description="namespace of the node (its topics: /NAMESPACE/NODE_NAME/...)"),
        DeclareLaunchArgument(
            "node_name", default_value="robust_equilibrium",
            description="name of the node"),
        Node(
            package=PACKAGE,
            executable="equilibrium_node",
            name=LaunchConfiguration("node_name"),
            namespace=LaunchConfiguration("namespace"),
            parameters=[LaunchConfiguration("params_file")],
            output="screen",
            emulate_tty=True,
        ),
    ])
