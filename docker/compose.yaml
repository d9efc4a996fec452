# The three nodes as three services of one image, on a shared ROS_DOMAIN_ID, over compose's
# bridge network (DDS discovery by multicast inside it: ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET).
# Not built or run in CI (no Docker engine there); the image's install steps are the ones CI tests.
#   docker compose -f docker/compose.yaml up
#   docker compose -f docker/compose.yaml -f docker/compose.host.yaml up   # host networking
# The plant starts stepping once controller and actuator have matched on every topic.
x-node: &node
  image: edt-tether
  build:
    context: ..
    dockerfile: docker/Dockerfile
  environment:
    ROS_DOMAIN_ID: "42"
  restart: "no"

services:
  plant:
    <<: *node
    command: ["plant_node", "--ros-args", "-p", "mode:=realtime", "-p", "real_time_factor:=100.0"]
  controller:
    <<: *node
    command: ["controller_node"]
  actuator:
    <<: *node
    command: ["actuator_node"]
  # Optional: `docker compose -f docker/compose.yaml --profile record up` also records every
  # topic into the bag directory ./recordings/run (rosbag2: run_0.mcap + metadata.yaml). The
  # image runs as uid 10001: create ./recordings writable by it first
  # (mkdir -p docker/recordings && sudo chown 10001 docker/recordings).
  recorder:
    <<: *node
    profiles: ["record"]
    command: ["edt", "record", "-a", "-o", "/recordings/run"]
    volumes:
      - ./recordings:/recordings
