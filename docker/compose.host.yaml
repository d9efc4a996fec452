# Host networking for every service of compose.yaml, so that nodes outside the containers (RViz,
# ros2 topic echo, edt echo on the host) see the same ROS graph:
#   docker compose -f docker/compose.yaml -f docker/compose.host.yaml up
# ipc: host as well: Fast DDS sees the participants of one host as local and sends them data by
# shared memory, which needs the same /dev/shm; without it discovery works and data does not.
# LOCALHOST keeps discovery on this machine, as `make run` does.
x-host: &host
  network_mode: host
  ipc: host
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST

services:
  plant:
    <<: *host
  controller:
    <<: *host
  actuator:
    <<: *host
  recorder:
    <<: *host
