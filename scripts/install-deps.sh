#!/usr/bin/env bash
# Installs, with apt-get, every Debian 12 package trnsim needs to build, test and plot.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build pkg-config git ca-certificates \
  libeigen3-dev libembree-dev libopencv-dev libpcl-dev libceres-dev \
  libgdal-dev gdal-bin libyaml-cpp-dev libspdlog-dev libfmt-dev libcli11-dev \
  nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev \
  libegl-dev libgl-dev libopengl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri \
  libepoxy-dev libopenmpi-dev openmpi-bin python3-matplotlib python3-numpy \
  clang-14 libclang-rt-14-dev clang-format ccache
