#!/bin/sh
# The identification pipeline on the MuJoCo as-built plant, in one command (from the source root):
#   hil/fit/asbuilt_pipeline.sh [OUT_DIR]          (RAPR=path/to/rapr, default build/hil/rapr)
# 1. rapr run the excitation and the held-out validation excitation on the as-built plant
#    (plant: {robot_file: scenes/robot/asbuilt/rapr9_asbuilt.yaml}, controller on the nominal file);
# 2. rapr fit dynamics (measured angles and applied torques only) -> the fitted robot file
#    scenes/robot/fitted/rapr9_asbuilt_fitted.yaml with fit.json / fit.md beside it;
# 3. rapr run the as-built scenarios with the paper's law (nominal model) and with the fitted model.
set -e
RAPR=${RAPR:-build/hil/rapr}
OUT=${1:-out/fit}
SC="$PWD/scenes/scenarios"   # absolute: the run resolves the controller robot file from it
mkdir -p "$OUT"
"$RAPR" run "$SC/excite_asbuilt.yaml" --quiet --out "$OUT/excite_asbuilt"
"$RAPR" run "$SC/excite_validate_asbuilt.yaml" --quiet --out "$OUT/excite_validate_asbuilt"
"$RAPR" fit dynamics "$OUT/excite_asbuilt" --validate "$OUT/excite_validate_asbuilt" \
  --out scenes/robot/fitted/rapr9_asbuilt_fitted.yaml
status=0
for s in asbuilt_accel_2g asbuilt_accel_2g_fitted; do
  "$RAPR" run "$SC/$s.yaml" --quiet --out "$OUT/$s" || status=1
done
exit $status
