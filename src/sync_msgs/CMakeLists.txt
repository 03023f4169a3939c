cmake_minimum_required(VERSION 3.8)
project(sync_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/DesiredState.msg"
  "msg/FormationShape.msg"
  "msg/NodeStatus.msg"
  "msg/RingStatus.msg"
  "msg/SyncError.msg"
  "srv/Abandon.srv"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
