#!/usr/bin/env bash
# Sets up (apt), builds and runs the whole ctest suite. This is the command README.md and .ci/run use.
# Extra arguments go to ctest (e.g. scripts/test.sh -L unit).
set -euo pipefail
cd "$(dirname "$0")/.."
RAPR_WITH_VCAN_GUEST=1 scripts/setup.sh
scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
cd "$BUILD_DIR"
ctest --output-on-failure -j"$(nproc)" --timeout 900 "$@"
