<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>edt_tether</name>
  <version>0.1.0</version>
  <description>Electrodynamic tether model, controllers, actuator model, offline simulator and ROS 2 nodes.</description>
  <maintainer email="edt@example.com">EDT flight software</maintainer>
  <license>Apache-2.0</license>

  <depend>rclpy</depend>
  <depend>std_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>edt_interfaces</depend>
  <depend>builtin_interfaces</depend>

  <!-- launch/edt_system.launch.py (ros2 launch); the pip install has no launch and uses edt launch -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
