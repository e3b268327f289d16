#!/usr/bin/env bash
# The README's main command: install packages, build, run the main job on the embedded
# defaults. Until the training issue lands there is no training job yet, so this prints
# `navrl --help` and runs the transport benchmark; arguments are passed to navrl instead.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${NAVRL_BUILD_DIR:-$root/build}
NAVRL_BUILD_TESTS=${NAVRL_BUILD_TESTS:-OFF} bash "$root/deploy/build.sh"
if [ "$#" -gt 0 ]; then
  exec "$build/bin/navrl" "$@"
fi
"$build/bin/navrl" --help
mkdir -p "$root/runs"
exec "$build/bin/navrl" bench dds --json "$root/runs/bench_dds.json"
