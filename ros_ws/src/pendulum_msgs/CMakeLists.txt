cmake_minimum_required(VERSION 3.8)
project(pendulum_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/JointCommand.msg"
  "msg/PlantStatus.msg"
  "msg/GolfStatus.msg"
  "msg/DoubleTransferStatus.msg"
  "msg/SphericalBalanceStatus.msg"
  "msg/GolfImpact.msg"
  "srv/Reset.srv"
  "srv/Calibrate.srv"
  "action/GolfSwing.action"
  "action/StateTransfer.action"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
