#!/usr/bin/env bash
# Sets up (apt), builds and runs the main job: the robot model at home, the workspace summary and the
# default HIL scenario with its report (metrics summary, metrics.json, per-tick CSV log and sidecar).
# Output goes to ${OUT_DIR:-out/main}.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
OUT_DIR=${OUT_DIR:-out/main}
RAPR="$BUILD_DIR/hil/rapr"
mkdir -p "$OUT_DIR"
echo '{"pose": {"position_m": [0, 0, 0.52], "quaternion_wxyz": [1, 0, 0, 0]}}' \
  | "$RAPR" model > "$OUT_DIR/model_home.json"
echo "rapr model at home -> $OUT_DIR/model_home.json"
"$RAPR" workspace --json "$OUT_DIR/workspace.json"
"$RAPR" run scenes/scenarios/default.yaml --out "$OUT_DIR/default"
