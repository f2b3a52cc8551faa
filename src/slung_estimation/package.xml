<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>slung_estimation</name>
  <version>0.1.0</version>
  <description>EKF of drone and payload (thesis eq. 4.28; pendulum rig eq. 4.17), its node.</description>
  <maintainer email="slung-dev@example.com">slung developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>slung_model</exec_depend>
  <exec_depend>slung_msgs</exec_depend>
  <exec_depend>slung_ros</exec_depend>

  <test_depend>python3-filterpy</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
