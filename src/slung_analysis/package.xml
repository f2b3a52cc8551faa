<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>slung_analysis</name>
  <version>0.1.0</version>
  <description>Bags in, results out: series, summary, metrics, report, figures, offline replay.</description>
  <maintainer email="slung-dev@example.com">slung developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>slung_bringup</exec_depend>
  <exec_depend>slung_control</exec_depend>
  <exec_depend>slung_estimation</exec_depend>
  <exec_depend>slung_lidar</exec_depend>
  <exec_depend>slung_model</exec_depend>
  <exec_depend>slung_sim</exec_depend>
  <exec_depend>slung_tuning</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
