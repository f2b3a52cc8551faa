<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>slung_tuning</name>
  <version>0.1.0</version>
  <description>Offline controller evaluation: batched closed loop, eq. 6.46 objective, PSO.</description>
  <maintainer email="slung-dev@example.com">slung developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>slung_control</exec_depend>
  <exec_depend>slung_model</exec_depend>
  <exec_depend>slung_sim</exec_depend>

  <test_depend>python3-pyswarms</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
