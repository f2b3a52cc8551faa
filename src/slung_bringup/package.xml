<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>slung_bringup</name>
  <version>0.1.0</version>
  <description>Scenarios, the slung CLI, graph runner, recorder, player and report.</description>
  <maintainer email="slung-dev@example.com">slung developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-foxglove-sdk</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- message packages of the recorded topics, imported by type name (core/topics.py) -->
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>slung_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pyproj</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>slung_control</exec_depend>
  <exec_depend>slung_estimation</exec_depend>
  <exec_depend>slung_lidar</exec_depend>
  <exec_depend>slung_model</exec_depend>
  <exec_depend>slung_ros</exec_depend>
  <exec_depend>slung_sim</exec_depend>
  <exec_depend>slung_tuning</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>

  <test_depend>python3-distributed</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-pil</test_depend>
  <test_depend>python3-mcap-ros2</test_depend>
  <test_depend>python3-pytest</test_depend>
  <!-- the consumers of the exported traces, reading them back (test_survey.py) -->
  <test_depend>python3-readgssi</test_depend>
  <test_depend>python3-impdar</test_depend>
  <test_depend>python3-pandas</test_depend>
  <test_depend>python3-pynmea2</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
