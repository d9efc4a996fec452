<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>edt_tether</name>
  <version>0.1.0</version>
  <description>Electrodynamic tether model, controllers, actuator model, offline simulator and ROS 2 nodes.</description>
  <maintainer email="edt@example.com">EDT flight software</maintainer>
  <license>Apache-2.0</license>

  <!-- Every key below is checked against the imports of the package by
       tests/unit/test_package_manifest.py; keys ending in -pip are defined in rosdep.yaml. -->

  <buildtool_depend>python3-setuptools</buildtool_depend>

  <!-- ROS 2 client library and interfaces -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>edt_interfaces</exec_depend>

  <!-- launch/edt_system.launch.py (ros2 launch); the pip install has no launch and uses edt launch -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Numerics, plots, parameter files: rosdistro system keys -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <!-- No system key for Ubuntu 24.04 in rosdistro: pip keys of rosdep.yaml -->
  <exec_depend>python3-control-pip</exec_depend>
  <exec_depend>python3-numba-pip</exec_depend>
  <exec_depend>python3-distributed-pip</exec_depend>
  <exec_depend>python3-pyarrow-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>

  <!-- colcon test runs the repository's unit tests (setup.cfg) -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
