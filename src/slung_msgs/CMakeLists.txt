cmake_minimum_required(VERSION 3.8)
project(slung_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/MotorCommand.msg"
  "msg/SlungState.msg"
  "msg/PayloadDetection.msg"
  "msg/SlungEstimate.msg"
  "msg/ControllerStatus.msg"
  "msg/EstimateProgress.msg"
  "msg/GroundEstimate.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

# The .msg sources are installed too: the recorder embeds them in bags as message definitions.
ament_export_dependencies(rosidl_default_runtime)
ament_package()
