<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wires_plant</name>
  <version>0.1.0</version>
  <description>6-DOF winged-rocket plant: rigid body, WGS84, US-1976 atmosphere, aerodynamic database, wind, gusts, turbulence.</description>
  <maintainer email="wires-sim@users.noreply.invalid">WIRES simulator developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>wires_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
