<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>wc_vibration</name>
  <version>0.1.0</version>
  <description>
    Real-time 8-DOF occupant-wheelchair vibration model: segment accelerations, seat
    transmissibility and ISO 2631-1 exposure from a base-excitation topic, with switchable cushions
    and rosbags-based road-course replay. rosbags and the MCAP reader are pip-only (pip install rosbags mcap zstandard lz4); studies
    (wc-vibration study) need Dask, pyarrow and threadpoolctl (pip install 'dask[distributed]' pyarrow threadpoolctl);
    TDMS and Excel recordings need npTDMS and fastexcel (pip install nptdms fastexcel), also pip-only.
  </description>
  <maintainer email="maintainers@wc-vibration.org">wc_vibration maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-jinja2</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
