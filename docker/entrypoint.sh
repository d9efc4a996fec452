#!/bin/sh
# Runs one console script of the image's venv (see docker/Dockerfile).
set -e
command=${1:?"name a program: plant_node, controller_node, actuator_node or edt"}
shift
exec "$(dirname "$0")/../.venv/bin/$command" "$@"
