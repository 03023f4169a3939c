<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sync_bench</name>
  <version>0.1.0</version>
  <description>The project's benchmarks (bench.sh, analyze.sh bench) and the floor they are measured against; not needed to run the stack.</description>
  <maintainer email="maintainers@sync-control.invalid">sync-control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sync_msgs</exec_depend>
  <exec_depend>sync_control</exec_depend>
  <exec_depend>sync_sim</exec_depend>
  <exec_depend>sync_tools</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
