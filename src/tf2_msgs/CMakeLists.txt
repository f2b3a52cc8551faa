# tf2_msgs/TFMessage for installs without geometry2 (the ROS 2 wheels on PyPI have none).
# A sourced /opt/ros/jazzy keeps its own tf2_msgs: the Makefile skips this package there.
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
