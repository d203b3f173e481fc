<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vsd_core</name>
  <version>0.1.0</version>
  <description>ROS-free core of vsd: the arm description (DH Table 1) and its MuJoCo model, quaternion and Euler-angle math, kinematics and dynamics terms, and the physics stepper.</description>
  <maintainer email="vsd-maintainers@example.com">vsd maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- mujoco (PyPI "mujoco") has no rosdep key: install it with pip, see README. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
