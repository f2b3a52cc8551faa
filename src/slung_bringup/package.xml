<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>slung_bringup</name>
  <version>0.1.0</version>
  <description>Runs the graph: scenarios, runner, container, recorder, player, live view.</description>
  <maintainer email="slung-dev@example.com">slung developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-foxglove-sdk</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>slung_control</exec_depend>
  <exec_depend>slung_estimation</exec_depend>
  <exec_depend>slung_lidar</exec_depend>
  <exec_depend>slung_model</exec_depend>
  <exec_depend>slung_msgs</exec_depend>
  <exec_depend>slung_ros</exec_depend>
  <exec_depend>slung_sim</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>slung_tuning</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
