# One image for every node of the system. It installs exactly what `make run` / `make test`
# install (.ci/system-deps.sh, then `make venv` from requirements.txt); CI tests those steps on a
# fresh clone but does not build this file (no Docker engine there).
#   docker build -f docker/Dockerfile -t edt-tether .
#   docker run --rm edt-tether plant_node --ros-args -p mode:=realtime
FROM debian:bookworm-slim

# Paths below are inside the image: the repository is copied to $EDT_HOME.
ENV EDT_HOME=/opt/edt
WORKDIR $EDT_HOME
COPY . .
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 make ca-certificates \
    && ./.ci/system-deps.sh python3 \
    && PIP_NO_CACHE_DIR=1 make venv \
    && rm -rf /var/lib/apt/lists/*

# What the Makefile's ROS_ENV sets; SUBNET (not LOCALHOST) so that containers discover each other.
ENV AMENT_PREFIX_PATH=$EDT_HOME/.venv \
    ROS_LOG_DIR=$EDT_HOME/log/ros \
    ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET \
    PATH=$EDT_HOME/.venv/bin:$PATH

# The first argument names a console script of the venv: plant_node, controller_node,
# actuator_node or edt; the rest are its arguments.
# exec form resolves the relative path against WORKDIR
ENTRYPOINT ["docker/entrypoint.sh"]
CMD ["edt", "launch", "--mode", "lockstep"]
