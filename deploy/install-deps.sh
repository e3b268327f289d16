#!/usr/bin/env bash
# Installs every Debian 12 package navrl needs to build, test and run.
# This is the only install recipe: the README, .ci/run and docker/Dockerfile all call it.
# Idempotent: apt-get skips what is already installed.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config ccache git
  # DDS (DESIGN.md §8)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  # math, physics, vision, optimisation
  libeigen3-dev libode-dev libopencv-dev libceres-dev
  # learning and rendering
  libtorch-dev libembree-dev
  # config, CLI, storage
  libyaml-cpp-dev libcli11-dev libsqlite3-dev libhdf5-dev libssl-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # an optimised BLAS for libtorch (Debian otherwise falls back to ATLAS's generic one)
  libopenblas0-openmp
  # multi-host test harness (network namespaces) and process tools
  iproute2 procps
  # the deployment-file check (tests/deploy/check_deploy_files.py)
  python3 python3-yaml
  # interoperability (tests/interop, deploy/python): another DDS vendor built from idl/,
  # PyTorch, NumPy, ONNX and OpenCV's Python bindings for exported policies
  cyclonedds-dev cyclonedds-tools python3-torch python3-numpy python3-onnx python3-opencv
)

if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=sudo
else
  sudo_cmd=
fi

export DEBIAN_FRONTEND=noninteractive
$sudo_cmd apt-get update -q
$sudo_cmd apt-get install -y -q --no-install-recommends "${packages[@]}"
echo "install-deps: all ${#packages[@]} packages present"
