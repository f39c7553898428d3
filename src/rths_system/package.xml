<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rths_system</name>
  <version>0.1.0</version>
  <description>Scenarios, off-line closed loop, graph launch in a loopback sandbox, latency monitor, bag recorder, inspection and post-processing.</description>
  <maintainer email="rths@example.org">rths maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>rths_bridge</exec_depend>
  <exec_depend>rths_damper</exec_depend>
  <exec_depend>rths_controller</exec_depend>
  <exec_depend>rths_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rths_interfaces</exec_depend>
  <exec_depend>python3-pytest</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
