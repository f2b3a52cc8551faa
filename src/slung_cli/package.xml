<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>slung_cli</name>
  <version>0.1.0</version>
  <description>The slung command line: parses arguments, calls the packages doing the work.</description>
  <maintainer email="slung-dev@example.com">slung developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>slung_analysis</exec_depend>
  <exec_depend>slung_bringup</exec_depend>
  <exec_depend>slung_control</exec_depend>
  <exec_depend>slung_estimation</exec_depend>
  <exec_depend>slung_experiments</exec_depend>
  <exec_depend>slung_model</exec_depend>
  <exec_depend>slung_ros</exec_depend>
  <exec_depend>slung_survey</exec_depend>
  <exec_depend>slung_tuning</exec_depend>

  <test_depend>python3-distributed</test_depend>
  <test_depend>python3-impdar</test_depend>
  <test_depend>python3-matplotlib</test_depend>
  <test_depend>python3-mcap</test_depend>
  <test_depend>python3-mcap-ros2</test_depend>
  <test_depend>python3-pandas</test_depend>
  <test_depend>python3-pil</test_depend>
  <test_depend>python3-pynmea2</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-readgssi</test_depend>
  <test_depend>python3-rosbags</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>slung_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
