"""The ROS-free protocol pieces of the node layer, unit-tested without rclpy.

- :mod:`~edt_tether.protocol.sequencing`: which step indices a node accepts (Enum verdict);
- :mod:`~edt_tether.protocol.join`: the join gate of a node (re)joining a running loop;
- :mod:`~edt_tether.protocol.monitors`: the controller's holds and actuator-following check;
- :mod:`~edt_tether.protocol.supervision`: edt launch's supervision policy (exits, respawns,
  stalls, scheduled kills).
"""
