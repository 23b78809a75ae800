<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wires_control</name>
  <version>0.1.0</version>
  <description>Hierarchical dynamic-inversion attitude control, pseudo-inputs, servo models, pitch SAS and analysis tools.</description>
  <maintainer email="wires-sim@users.noreply.invalid">WIRES simulator developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>wires_msgs</exec_depend>
  <exec_depend>wires_plant</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
