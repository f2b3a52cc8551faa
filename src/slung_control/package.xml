<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>slung_control</name>
  <version>0.1.0</version>
  <description>Flight control: fractional operators, IO/FO cascade, SMC, mixer, trajectory.</description>
  <maintainer email="slung-dev@example.com">slung developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <test_depend>rclpy</test_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>slung_model</exec_depend>
  <exec_depend>slung_msgs</exec_depend>
  <exec_depend>slung_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
