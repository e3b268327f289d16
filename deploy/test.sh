#!/usr/bin/env bash
# The README's test command: install packages, build, run the whole suite (ctest).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${NAVRL_BUILD_DIR:-$root/build}
NAVRL_BUILD_TESTS=ON bash "$root/deploy/build.sh"
# A process killed earlier may have left Fast DDS shared-memory segments behind.
fastdds shm clean >/dev/null 2>&1 || true
ctest --test-dir "$build" -j "$(nproc)" --output-on-failure --timeout 600
