# One image for every node of the system. It installs exactly what `make run` / `make test`
# install (.ci/system-deps.sh, then `make venv` from requirements.txt); CI tests those steps on a
# fresh clone but does not build this file (no Docker engine there).
#   docker build -f docker/Dockerfile -t edt-tether .
#   docker run --rm edt-tether plant_node --ros-args -p mode:=realtime
FROM debian:bookworm-slim

WORKDIR /opt/edt
COPY . .
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 make ca-certificates \
    && ./.ci/system-deps.sh python3 \
    && make venv \
    && rm -rf /var/lib/apt/lists/* /root/.cache/pip

# What the Makefile's ROS_ENV sets; SUBNET (not LOCALHOST) so that containers discover each other.
ENV AMENT_PREFIX_PATH=/opt/edt/.venv \
    ROS_LOG_DIR=/tmp/ros-log \
    ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET \
    PATH=/opt/edt/.venv/bin:$PATH

# The first argument names a console script of the venv: plant_node, controller_node,
# actuator_node or edt; the rest are its arguments.
ENTRYPOINT ["/opt/edt/docker/entrypoint.sh"]
CMD ["edt", "launch", "--mode", "lockstep"]
