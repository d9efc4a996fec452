"""Start plant_node, controller_node and actuator_node with the package's parameter files.

For ROS 2 installations (``ros2 launch edt_tether edt_system.launch.py``); the pip install has
no ``launch``/``launch_ros`` and uses ``edt launch`` instead, which starts the same console
scripts with the same YAML files. Arguments:

- ``mode`` (lockstep | realtime) and ``real_time_factor``: plant parameters;
- ``scenario``: optional path to a scenario YAML (keys of ``edt_tether.scenario.Scenario``, e.g.
  ``share/edt_tether/scenarios/fig8.yaml``); its values override the config files, mapped to node
  parameters by the same function ``edt launch`` uses;
- ``observer_count``: readers besides the loop's own (a ``ros2 bag record``, a
  ``ros2 topic echo``) that every node's loop writer must have matched before its first
  sample, so that they see every step from step 0.

Each node loads ``share/edt_tether/config/<node>.yaml`` first (its defaults: the paper's Fig. 8
maneuver). A node that exits ends the launch, as ``edt launch`` does.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "edt_tether"
NODES = ("plant_node", "controller_node", "actuator_node")


def _nodes(context, *args, **kwargs):
    """The three Node actions, with the scenario's values if a scenario file is given."""
    config_dir = os.path.join(get_package_share_directory(PACKAGE), "config")
    mode = LaunchConfiguration("mode").perform(context)
    real_time_factor = float(LaunchConfiguration("real_time_factor").perform(context))
    observer_count = int(LaunchConfiguration("observer_count").perform(context))
    scenario_path = LaunchConfiguration("scenario").perform(context)
    overrides = {name: {} for name in NODES}
    if scenario_path:
        from edt_tether.tools.launcher import load_scenario, node_parameters

        overrides = node_parameters(load_scenario(scenario_path), mode, real_time_factor,
                                    observer_count)
    overrides["plant_node"].update(mode=mode, real_time_factor=real_time_factor)
    for name in NODES:
        overrides[name]["observer_count"] = observer_count
    return [
        Node(
            package=PACKAGE,
            executable=name,
            name=name,
            output="screen",
            emulate_tty=True,
            parameters=[os.path.join(config_dir, name.removesuffix("_node") + ".yaml"), overrides[name]],
            on_exit=Shutdown(reason=f"{name} exited"),
        )
        for name in NODES
    ]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("mode", default_value="lockstep", choices=["lockstep", "realtime"],
                              description="lockstep: deterministic, as fast as DDS allows; "
                              "realtime: free-running at real_time_factor"),
        DeclareLaunchArgument("real_time_factor", default_value="1000.0",
                              description="realtime mode: sim seconds per wall-clock second"),
        DeclareLaunchArgument("scenario", default_value="",
                              description="scenario YAML (Scenario keys); empty: the config files"),
        DeclareLaunchArgument("observer_count", default_value="0",
                              description="extra readers each node's writer must match first"),
        OpaqueFunction(function=_nodes),
    ])
