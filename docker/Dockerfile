# One image for every node of the system, built in two stages. The build stage runs exactly what
# `make venv` runs on a fresh machine (.ci/system-deps.sh, then the Makefile's install steps, which
# CI tests on a fresh clone); the runtime stage holds the venv and the source, without the compiler,
# CMake or the Python headers. CI does not build this file (no Docker engine there);
# tests/unit/test_docker_files.py lints it with hadolint and checks its steps against CI's.
#   docker build -f docker/Dockerfile -t edt-tether .
#   docker run --rm edt-tether plant_node --ros-args -p mode:=realtime
# Paths are inside the image: the repository goes to /opt/edt in both stages, so that the venv's
# absolute paths (shebangs, the editable install of edt_tether) hold in the runtime stage.

FROM debian:bookworm-slim AS build
ENV EDT_HOME=/opt/edt
WORKDIR $EDT_HOME
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
# The script installs what it checks for (python3-venv, python3-dev, cmake, g++, make) as root.
COPY .ci/system-deps.sh .ci/system-deps.sh
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 ca-certificates \
    && ./.ci/system-deps.sh python3 \
    && rm -rf /var/lib/apt/lists/*
# Requirements and messages before the source: a code change rebuilds neither the pinned wheels
# nor the message package (the Makefile's own stamps, .venv/.installed-*).
COPY Makefile requirements.txt ./
COPY msg_defs msg_defs
RUN PIP_NO_CACHE_DIR=1 make .venv/.installed-pinned .venv/.installed-edt_interfaces
COPY src src
COPY launch_scripts launch_scripts
RUN PIP_NO_CACHE_DIR=1 make venv

FROM debian:bookworm-slim AS runtime
ENV EDT_HOME=/opt/edt
WORKDIR $EDT_HOME
# The venv's interpreter is the system python3.11; nothing is compiled at run time.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 \
    && rm -rf /var/lib/apt/lists/* \
    && groupadd --system --gid 10001 edt \
    && useradd --system --uid 10001 --gid 10001 --home-dir /home/edt --create-home \
        --shell /usr/sbin/nologin edt
COPY --from=build --chown=10001:10001 /opt/edt /opt/edt
COPY --chown=10001:10001 docker/entrypoint.sh docker/entrypoint.sh
# Not root: uid 10001 (a volume it writes to, e.g. compose's ./recordings, must allow that uid).
USER 10001:10001
# What the Makefile's ROS_ENV sets; SUBNET (not LOCALHOST) so that containers discover each other.
ENV AMENT_PREFIX_PATH=/opt/edt/.venv \
    ROS_LOG_DIR=/home/edt/ros_log \
    ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET \
    PATH=/opt/edt/.venv/bin:$PATH
# The first argument names a console script of the venv: plant_node, controller_node,
# actuator_node or edt; the rest are its arguments.
ENTRYPOINT ["/opt/edt/docker/entrypoint.sh"]
CMD ["edt", "launch", "--mode", "lockstep"]
