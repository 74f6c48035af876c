#!/usr/bin/env bash
# Sets up (apt), builds and runs the main job: the robot model at home, the workspace summary and the
# default HIL scenario with its report (report.html with key frames, plots and images; metrics.json,
# per-tick CSV log and sidecar) and the workspace images.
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
# The default run with its HTML report (images embedded; also in default/report_images/), the
# assertions as JUnit XML and the workspace images (offscreen, OSMesa).
"$RAPR" run scenes/scenarios/default.yaml --out "$OUT_DIR/default" --report \
  --junit "$OUT_DIR/default/junit.xml"
"$RAPR" render workspace --out "$OUT_DIR/workspace"
echo "main: open $OUT_DIR/default/report.html in a browser; workspace images in $OUT_DIR/workspace/"
