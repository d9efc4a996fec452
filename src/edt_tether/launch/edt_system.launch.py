"""Start plant_node, controller_node and actuator_node as managed nodes, driven by lifecycle events.

For ROS 2 installations (``ros2 launch edt_tether edt_system.launch.py``); the pip install has
no ``launch``/``launch_ros`` and uses ``edt launch`` instead, which starts the same console
scripts with the same YAML files and drives the same transitions through the lifecycle
services. Arguments:

- ``mode`` (lockstep | realtime) and ``real_time_factor``: plant parameters;
- ``scenario``: optional path to a scenario YAML (keys of ``edt_tether.scenario.Scenario``, e.g.
  ``share/edt_tether/scenarios/fig8.yaml``); its values override the config files, mapped to node
  parameters by the same function ``edt launch`` uses;
- ``namespace``: ROS namespace of the three nodes, their loop topics and the ``maneuver``
  action; their ``/clock`` is remapped to ``/<namespace>/clock`` (each tether has its own sim
  time), ``/diagnostics`` stays global; two launches with different namespaces share a domain.

Each node loads ``share/edt_tether/config/<node>.yaml`` first (its defaults: the paper's Fig. 8
maneuver) and starts with ``autostart: false``; the launch file emits the ``configure``
transition of each node at start and ``activate`` once the node reaches ``inactive``
(``OnStateTransition``). The plant steps once its loop peers have matched, so the order of the
activations does not matter; an observer that must see step 0 (``ros2 bag record``) is started
before the launch. A node that exits ends the launch, as ``edt launch`` does.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler, Shutdown
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from lifecycle_msgs.msg import Transition

PACKAGE = "edt_tether"
NODES = ("plant_node", "controller_node", "actuator_node")


def _transition(node, transition_id):
    return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(node),
                                       transition_id=transition_id))


def _nodes(context, *args, **kwargs):
    """The three LifecycleNode actions and their configure / activate events."""
    config_dir = os.path.join(get_package_share_directory(PACKAGE), "config")
    mode = LaunchConfiguration("mode").perform(context)
    real_time_factor = float(LaunchConfiguration("real_time_factor").perform(context))
    namespace = LaunchConfiguration("namespace").perform(context)
    scenario_path = LaunchConfiguration("scenario").perform(context)
    overrides = {name: {} for name in NODES}
    if scenario_path:
        from edt_tether.tools.launcher import load_scenario, node_parameters

        overrides = node_parameters(load_scenario(scenario_path), mode, real_time_factor)
    overrides["plant_node"].update(mode=mode, real_time_factor=real_time_factor)
    actions = []
    for name in NODES:
        node = LifecycleNode(
            package=PACKAGE,
            executable=name,
            name=name,
            namespace=namespace,
            output="screen",
            emulate_tty=True,
            parameters=[os.path.join(config_dir, name.removesuffix("_node") + ".yaml"),
                        {**overrides[name], "autostart": False}],
            # a namespaced tether runs on its own sim time (docs/ros.md, "Names and namespaces")
            remappings=[("/clock", f"/{namespace.strip('/')}/clock")] if namespace.strip("/") else [],
            on_exit=Shutdown(reason=f"{name} exited"),
        )
        actions += [
            node,
            RegisterEventHandler(OnStateTransition(
                target_lifecycle_node=node, goal_state="inactive",
                entities=[_transition(node, Transition.TRANSITION_ACTIVATE)])),
            _transition(node, Transition.TRANSITION_CONFIGURE),
        ]
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("mode", default_value="lockstep", choices=["lockstep", "realtime"],
                              description="lockstep: deterministic, as fast as DDS allows; "
                              "realtime: free-running at real_time_factor"),
        DeclareLaunchArgument("real_time_factor", default_value="1000.0",
                              description="realtime mode: sim seconds per wall-clock second"),
        DeclareLaunchArgument("scenario", default_value="",
                              description="scenario YAML (Scenario keys); empty: the config files"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="ROS namespace of the nodes, loop topics and action"),
        OpaqueFunction(function=_nodes),
    ])
