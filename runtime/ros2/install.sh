#!/usr/bin/env bash
# Makes target/ros2-venv, the Python environment the ROS 2 tests check pfnav against: Eclipse
# Cyclone DDS (the DDS ROS 2 ships; its Python binding brings the C library in its wheel) as an
# independent DDS peer, and rosbags, a ROS-free reader of ROS 2 bags. Pinned, so that a fresh
# machine tests against the same peers. Does nothing when the environment already has them.
set -euo pipefail
CYCLONEDDS_VERSION=11.0.1
ROSBAGS_VERSION=0.11.9
root="$(cd "$(dirname "$0")/../.." && pwd)"
venv="$root/target/ros2-venv"
if [ -x "$venv/bin/python3" ] &&
    "$venv/bin/python3" -c "
import importlib.metadata as m, sys
sys.exit(m.version('cyclonedds') != '$CYCLONEDDS_VERSION' or m.version('rosbags') != '$ROSBAGS_VERSION')
" 2>/dev/null; then
    echo "$venv: cyclonedds $CYCLONEDDS_VERSION and rosbags $ROSBAGS_VERSION already installed"
    exit 0
fi
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check \
    "cyclonedds==$CYCLONEDDS_VERSION" "rosbags==$ROSBAGS_VERSION"
echo "$venv: cyclonedds $CYCLONEDDS_VERSION and rosbags $ROSBAGS_VERSION installed"
