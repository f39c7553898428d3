<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rths_common</name>
  <version>0.1.0</version>
  <description>Shared glue of the rths nodes: the loopback-only sandbox, topic names and QoS, stamps and heartbeats, the rosbags type store of rths_interfaces.</description>
  <maintainer email="rths@example.org">rths maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rths_interfaces</exec_depend>
  <exec_depend>iproute2</exec_depend>
  <exec_depend>util-linux</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
