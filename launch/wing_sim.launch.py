"""Launch wing_sim_node with its parameter file, and wing_sim_recorder (ros2 launch wing_sim wing_sim.launch.py).

Arguments (ros2 launch wing_sim wing_sim.launch.py NAME:=VALUE):
  params_file   the node's parameters (default: share/wing_sim/config/wing_sim.yaml)
  record        true: run wing_sim_recorder as well (default true)
  bag           the recorder's bag directory (default wing_sim_bag; must not exist)
  rerun         the node's rerun sink: off | save:PATH | connect[:URL] | spawn | serve (default off)
  use_sim_time  true: the node publishes /clock (publish_clock) and the recorder stamps with it, so
                the bag's times are simulated time like the message headers (default false)

Written against the launch / launch_ros API of ROS 2 Jazzy (Node, DeclareLaunchArgument,
IfCondition, LaunchConfiguration, FindPackageShare); test/test_launch_file.py checks that every
executable, package and file it names exists in the installed package.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    params_file = LaunchConfiguration("params_file")
    record = LaunchConfiguration("record")
    bag = LaunchConfiguration("bag")
    use_sim_time = LaunchConfiguration("use_sim_time")
    record_wall = PythonExpression(["'", record, "' == 'true' and '", use_sim_time, "' != 'true'"])
    record_sim = PythonExpression(["'", record, "' == 'true' and '", use_sim_time, "' == 'true'"])
    return LaunchDescription([
        DeclareLaunchArgument("params_file",
                              default_value=PathJoinSubstitution([FindPackageShare("wing_sim"), "config", "wing_sim.yaml"]),
                              description="wing_sim_node parameter file (ros__parameters)"),
        DeclareLaunchArgument("record", default_value="true", description="also run wing_sim_recorder"),
        DeclareLaunchArgument("bag", default_value="wing_sim_bag", description="bag directory of the recorder"),
        DeclareLaunchArgument("rerun", default_value="off",
                              description="rerun sink of the node: off | save:PATH | connect[:URL] | spawn | serve"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="publish /clock from the node and record on simulated time"),
        Node(package="wing_sim", executable="wing_sim_node", name="wing_sim", output="screen",
             parameters=[params_file, {"rerun": LaunchConfiguration("rerun"), "publish_clock": use_sim_time}]),
        Node(package="wing_sim", executable="wing_sim_recorder", name="wing_sim_recorder", output="screen",
             arguments=["-o", bag], condition=IfCondition(record_wall)),
        Node(package="wing_sim", executable="wing_sim_recorder", name="wing_sim_recorder", output="screen",
             arguments=["-o", bag, "--use-sim-time"], condition=IfCondition(record_sim)),
    ])
