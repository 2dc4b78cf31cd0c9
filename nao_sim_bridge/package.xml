<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nao_sim_bridge</name>
  <version>0.1.0</version>
  <description>MuJoCo model of the NAO V6 and the simulation bridge node (the robot of the graph), plus the MCAP recorder and player.</description>
  <maintainer email="maintainers@nao-gait-stack.invalid">NAO gait stack maintainers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- pip-installed from requirements/base.txt (no apt package of these versions) -->
  <exec_depend>python3-mujoco</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <!-- optional: with tf2_msgs the bridge publishes /tf live (else the recorder derives it) -->
  <exec_depend>tf2_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
