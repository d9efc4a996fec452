"""The names and exit codes every node, tool and test uses: the one place they are defined.

Names (docs/ros.md, "Names and namespaces")
- The loop topics, the viewer topics and the action are *relative* names: a node resolves them
  in its namespace, so ``-r __ns:=/tether_b`` moves a whole tether (``/tether_b/edt/tether_state``,
  ``/tether_b/maneuver``) and two tethers share a ROS domain without colliding.
- ``/clock`` and ``/diagnostics`` stay absolute, as ROS expects them: a ``use_sim_time`` node
  subscribes to ``/clock`` whatever its namespace, and diagnostic aggregators read one
  ``/diagnostics``. A node's status on /diagnostics is named by its fully qualified name
  without the leading slash (``plant_node``, ``tether_b/plant_node``: :func:`status_name`), so
  the statuses of two tethers stay apart.
- A node's defaults (``config/<node>.yaml``) belong to its executable, not to its runtime
  name: ``ros2 run edt_tether plant_node --ros-args -r __node:=plant_b`` still reads
  ``plant.yaml``.

Exit codes (docs/cli.md and docs/ros.md show this table)
== =======================================================================================
0  the command or run completed without a failure
1  the run completed with a failure (divergence, model limit), or a node stopped on an
   unexpected error
2  usage: bad arguments, scenario or parameter values (nothing was started or applied)
3  ``edt launch``: a node exited early (the message names it, its status and the sim time)
4  timeout (``edt launch --timeout``, a loop that stalled, nodes that never matched)
130 interrupted (Ctrl-C, SIGTERM)
== =======================================================================================
"""

from __future__ import annotations

#: The three loop topics (relative: resolved in the node's namespace).
TETHER_STATE_TOPIC = "edt/tether_state"
RESISTANCE_COMMAND_TOPIC = "edt/resistance_command"
ACTUATOR_STATE_TOPIC = "edt/actuator_state"
LOOP_TOPICS = (TETHER_STATE_TOPIC, RESISTANCE_COMMAND_TOPIC, ACTUATOR_STATE_TOPIC)
#: Standard-message views of the state for RViz / Foxglove (relative).
SUBSATELLITE_POSITION_TOPIC = "edt/subsatellite_position"
TETHER_MARKER_TOPIC = "edt/tether_marker"
VIEWER_TOPICS = (SUBSATELLITE_POSITION_TOPIC, TETHER_MARKER_TOPIC)
#: Global topics, as ROS expects them.
CLOCK_TOPIC = "/clock"
DIAGNOSTICS_TOPIC = "/diagnostics"
#: The controller's Maneuver action (relative).
MANEUVER_ACTION = "maneuver"

#: Node names: each executable's default name and the key of its ``config/<role>.yaml``.
PLANT_NODE = "plant_node"
CONTROLLER_NODE = "controller_node"
ACTUATOR_NODE = "actuator_node"
INJECT_NODE = "inject_node"
LAUNCHER_NODE = "edt_launcher"
NODE_NAMES = (PLANT_NODE, CONTROLLER_NODE, ACTUATOR_NODE)
#: The node that publishes each loop topic.
TOPIC_PUBLISHERS = {TETHER_STATE_TOPIC: PLANT_NODE, RESISTANCE_COMMAND_TOPIC: CONTROLLER_NODE,
                    ACTUATOR_STATE_TOPIC: ACTUATOR_NODE}

#: History depths of the three loop topics (nodes/common.py says why): writers, the loop's
#: readers, observers (the launcher, recorders).
LOOP_WRITER_DEPTH = 1000
LOOP_READER_DEPTH = 10
OBSERVER_DEPTH = 100_000

EXIT_OK = 0
EXIT_RUN_FAILED = 1
#: A node that stopped on an unexpected error.
EXIT_ERROR = 1
EXIT_USAGE = 2
#: A node that cannot start (or configure) with its parameters: a usage error.
EXIT_CONFIG = EXIT_USAGE
EXIT_NODE_DIED = 3
EXIT_TIMEOUT = 4
EXIT_INTERRUPTED = 130


def normalize_namespace(namespace: str | None) -> str:
    """``tether_b``, ``/tether_b/`` -> ``/tether_b``; None or empty -> ``/``.

    Raises
    ------
    ValueError
        ``namespace = ... is not a valid ROS namespace`` (one line), for an invalid name.
    """
    text = (namespace or "").strip()
    name = "/" + text.strip("/")
    if name == "/":
        return name
    parts = name[1:].split("/")
    for part in parts:
        if not part or not (part[0].isalpha() or part[0] == "_") or not all(
                ch.isalnum() or ch == "_" for ch in part) or "__" in part:
            raise ValueError(f"namespace = {namespace!r} is not a valid ROS namespace: segments of "
                             "letters, digits and single underscores, not starting with a digit")
    return name


def resolve(name: str, namespace: str | None = "/") -> str:
    """The absolute name of ``name`` in ``namespace`` (an absolute ``name`` stays as it is)."""
    if name.startswith("/"):
        return name
    namespace = normalize_namespace(namespace)
    return f"/{name}" if namespace == "/" else f"{namespace}/{name}"


def relative(name: str) -> str:
    """A loop topic given either way (``/edt/x`` or ``edt/x``) as its relative contract name."""
    return name[1:] if name.startswith("/edt/") else name


def clock_topic(namespace: str | None = "/") -> str:
    """The sim-time clock of a run in ``namespace``: ``/clock`` in the root namespace,
    ``/<ns>/clock`` in another (``edt launch --namespace`` remaps the nodes' ``/clock`` there).

    Two tethers in one domain run on different sim times: with one ``/clock`` each
    ``use_sim_time`` node would jump between both (the actuator watchdog tripped on the other
    tether's time, seen in the two-namespace system test)."""
    namespace = normalize_namespace(namespace)
    return CLOCK_TOPIC if namespace == "/" else f"{namespace}{CLOCK_TOPIC}"


def status_name(node_name: str, namespace: str | None = "/") -> str:
    """The /diagnostics status name of a node: its fully qualified name without the leading ``/``."""
    return resolve(node_name, namespace)[1:]
