# rosdep keys tetrabot_ros needs that rosdistro does not have (yet): a rosdep source of
# this package's own (REP 125). Listed once in /etc/ros/rosdep/sources.list.d/, then
# `rosdep update` (README: "On a ROS 2 Jazzy lab PC (apt)"). Keys rosdistro already
# has are not repeated here. The -pip keys are installed by rosdep's pip installer:
# on Ubuntu 24.04 (PEP 668) it needs PIP_BREAK_SYSTEM_PACKAGES=1 (README).

# Chunk compression of MCAP bags (tetrabot_ros/bag): the distributions' own packages.
python3-lz4:
  debian: [python3-lz4]
  fedora: [python3-lz4]
  ubuntu: [python3-lz4]
python3-zstandard:
  debian: [python3-zstandard]
  fedora: [python3-zstandard]
  ubuntu: [python3-zstandard]

# MCAP record/replay and the regression bags: on PyPI only.
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  fedora:
    pip:
      packages: [mcap]
  osx:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-mcap-ros2-support-pip:
  debian:
    pip:
      packages: [mcap-ros2-support]
  fedora:
    pip:
      packages: [mcap-ros2-support]
  osx:
    pip:
      packages: [mcap-ros2-support]
  ubuntu:
    pip:
      packages: [mcap-ros2-support]

# NI-DAQmx cards (pressure_driver backend:=nidaqmx, daq_joystick source:=nidaqmx): on
# PyPI only; the cards also need NI's driver (`python3 -m nidaqmx installdriver`).
python3-nidaqmx-pip:
  debian:
    pip:
      packages: [nidaqmx]
  fedora:
    pip:
      packages: [nidaqmx]
  ubuntu:
    pip:
      packages: [nidaqmx]
