"""The ROS-free protocol pieces of the node layer, unit-tested without rclpy.

- :mod:`~edt_tether.protocol.sequencing`: which step indices a node accepts (Enum verdict);
- :mod:`~edt_tether.protocol.join`: the join gate of a node (re)joining a running loop;
- :mod:`~edt_tether.protocol.monitors`: the controller's holds and actuator-following check;
- :mod:`~edt_tether.protocol.laws`: the controller's law installation (retarget, rebuild);
- :mod:`~edt_tether.protocol.goals`: Maneuver goal acceptance, feedback values and verdict;
- :mod:`~edt_tether.protocol.checks`: the field and stamp checks of incoming messages;
- :mod:`~edt_tether.protocol.cdr`: the loop messages' CDR bytes read and written without rosidl;
- :mod:`~edt_tether.protocol.status`: the bookkeeping behind a node's /diagnostics;
- :mod:`~edt_tether.protocol.transitions`: lifecycle transition availability;
- :mod:`~edt_tether.protocol.supervision`: edt launch's supervision policy (exits, respawns,
  stalls, scheduled kills).

The closed-loop step itself (its phases, shared with ``simulate()``) is :mod:`edt_tether.loop`.
"""
