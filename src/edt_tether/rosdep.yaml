# rosdep keys of edt_tether's Python dependencies that rosdistro's rosdep/python.yaml lacks, or
# defines without a rule for Ubuntu 24.04 (noble), the platform of ROS 2 Jazzy. Each installs the
# PyPI project of requirements.txt (rosdep installs the newest version; requirements.txt has the
# tested pins). Register once per machine (docs/ros_install.md):
#   echo "yaml file://$PWD/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-edt-tether.list
#   rosdep update
# The ROS build farm accepts no pip keys: a release to it needs system packages for these.
python3-control-pip:
  debian:
    pip:
      packages: [control]
  ubuntu:
    pip:
      packages: [control]
python3-numba-pip:
  debian:
    pip:
      packages: [numba]
  ubuntu:
    pip:
      packages: [numba]
python3-distributed-pip:
  debian:
    pip:
      packages: [distributed]
  ubuntu:
    pip:
      packages: [distributed]
python3-pyarrow-pip:
  debian:
    pip:
      packages: [pyarrow]
  ubuntu:
    pip:
      packages: [pyarrow]
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-mcap-ros2-support-pip:
  debian:
    pip:
      packages: [mcap-ros2-support]
  ubuntu:
    pip:
      packages: [mcap-ros2-support]
