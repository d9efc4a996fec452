# The three nodes as three services of one image, on a shared ROS_DOMAIN_ID.
# Not built or run in CI (no Docker engine there); the image's install steps are the ones CI tests.
#   docker compose -f docker/compose.yaml up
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
  # topic to ./recordings/run.mcap (rosbag2-compatible; `edt record --repair` if it was killed).
  recorder:
    <<: *node
    profiles: ["record"]
    command: ["edt", "record", "/recordings/run.mcap"]
    volumes:
      - ./recordings:/recordings
