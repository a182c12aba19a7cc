<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tetrabot_ros</name>
  <version>0.1.0</version>
  <description>
    Teleoperation of a soft-limbed tetrahedral robot: constant-curvature limb
    kinematics, crawling and turning gaits, joystick mapping, pneumatic pressure
    drivers, topple remapping and stereo depth.
  </description>
  <maintainer email="maintainers@tetrabot-ros.dev">tetrabot_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>stereo_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>joy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <!-- One ROS_DOMAIN_ID per run (tests, demo, benchmarks): tetrabot_ros/domains.py. -->
  <exec_depend>domain_coordinator</exec_depend>
  <!-- Keys rosdistro lacks are in rosdep/tetrabot_ros.yaml (README, lab PC install). -->
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>
  <exec_depend>python3-nidaqmx-pip</exec_depend>
  <!-- operator_console's web server (README, "Operator console"). -->
  <exec_depend>python3-aiohttp</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-psutil</test_depend>
  <!-- ament_lint registers the `linter` pytest marker the lint tests carry. -->
  <test_depend>ament_lint</test_depend>
  <!-- test/test_package.py: colcon build, colcon list and catkin_pkg. -->
  <test_depend>python3-catkin-pkg</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>
  <!-- test/test_lab_pc_install.py resolves these keys with rosdep. -->
  <test_depend>python3-rosdep</test_depend>
  <!-- An independent reader of our bags (test_bag_core, test_bag_ros, test_regression). -->
  <test_depend>python3-rosbags-pip</test_depend>
  <!-- test/ros/test_operator_console.py: a real Chromium (chromium, chromium-driver). -->
  <test_depend>python3-selenium</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
