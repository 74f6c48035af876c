#!/usr/bin/env bash
# Sets up (apt), builds and runs the main job. Output goes to ${OUT_DIR:-out/main}.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
OUT_DIR=${OUT_DIR:-out/main}
mkdir -p "$OUT_DIR"
echo '{"pose": {"position_m": [0, 0, 0.52], "quaternion_wxyz": [1, 0, 0, 0]}}' \
  | "$BUILD_DIR/hil/rapr" model > "$OUT_DIR/model_home.json"
echo "rapr model at home -> $OUT_DIR/model_home.json"
"$BUILD_DIR/hil/rapr" workspace --json "$OUT_DIR/workspace.json"
