#!/usr/bin/env bash
# Installs the Debian packages (deploy/install-deps.sh) and builds navrl into ./build.
# Incremental: a second run only rebuilds what changed.
# Env: NAVRL_BUILD_DIR (default build), NAVRL_BUILD_TESTS (ON), NAVRL_SKIP_DEPS=1 to skip apt.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${NAVRL_BUILD_DIR:-$root/build}
if [ "${NAVRL_SKIP_DEPS:-0}" != 1 ]; then
  bash "$root/deploy/install-deps.sh"
fi
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DNAVRL_BUILD_TESTS="${NAVRL_BUILD_TESTS:-ON}"
cmake --build "$build" -j "$(nproc)"
