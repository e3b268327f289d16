#!/usr/bin/env bash
# The README's main command: install packages, build, and run the main job — `navrl train`
# on the embedded defaults (fast preset, one actor per core, 15-minute budget) into a fresh
# run directory runs/train-<UTC time>, with runs/latest pointing at it. Arguments are passed
# to `navrl train` (e.g. --max-minutes 60, --until-level 2, --preset thesis).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${NAVRL_BUILD_DIR:-$root/build}
# Keep a test-enabled build dir as it is; otherwise build the binary alone.
if grep -qs 'NAVRL_BUILD_TESTS:BOOL=ON' "$build/CMakeCache.txt"; then
  default_tests=ON
else
  default_tests=OFF
fi
NAVRL_BUILD_TESTS=${NAVRL_BUILD_TESTS:-$default_tests} bash "$root/deploy/build.sh"
run_dir="$root/runs/train-$(date -u +%Y%m%d-%H%M%S)"
mkdir -p "$run_dir"
ln -sfn "$run_dir" "$root/runs/latest"
cd "$root"
exec "$build/bin/navrl" train --run-dir "$run_dir" "$@"
