#!/bin/sh
# The identification pipeline on the MuJoCo as-built plant, in one command (from the source root):
#   hil/fit/asbuilt_pipeline.sh [OUT_DIR]          (RAPR=path/to/rapr, default build/hil/rapr)
# 1. rapr run the excitation and the held-out validation excitation on the as-built plant
#    (plant: {robot_file: scenes/robot/asbuilt/rapr9_asbuilt.yaml}, controller on the nominal file);
# 2. rapr fit kinematics (encoder angles + the tracker's noisy poses) -> the calibrated robot file
#    scenes/robot/fitted/rapr9_asbuilt_calibrated.yaml (the encoder zero offsets; --no-lengths: the
#    dynamics fit needs the three legs alike, and the as-built legs are the nominal ones) with
#    kinematics_fit.json / kinematics_fit.md beside it;
# 3. rapr fit dynamics on the calibrated kinematics (measured angles and applied torques only) ->
#    the fitted robot file scenes/robot/fitted/rapr9_asbuilt_fitted.yaml (it keeps the calibrated
#    offsets) with fit.json / fit.md beside it;
# 4. rapr run every as-built scenario and collab_fig5 variant, with the paper's law on the nominal
#    model and with the fitted model; a summary table of their metrics at the end.
set -e
RAPR=${RAPR:-build/hil/rapr}
OUT=${1:-out/fit}
SC="$PWD/scenes/scenarios"   # absolute: the run resolves the controller robot file from it
FIT=scenes/robot/fitted
mkdir -p "$OUT"
"$RAPR" run "$SC/excite_asbuilt.yaml" --quiet --out "$OUT/excite_asbuilt"
"$RAPR" run "$SC/excite_validate_asbuilt.yaml" --quiet --out "$OUT/excite_validate_asbuilt"
"$RAPR" fit kinematics "$OUT/excite_asbuilt" --validate "$OUT/excite_validate_asbuilt" --no-lengths \
  --out "$FIT/rapr9_asbuilt_calibrated.yaml"
"$RAPR" fit dynamics "$OUT/excite_asbuilt" --validate "$OUT/excite_validate_asbuilt" \
  --robot "$FIT/rapr9_asbuilt_calibrated.yaml" --out "$FIT/rapr9_asbuilt_fitted.yaml"
status=0
for s in asbuilt_accel_2g asbuilt_accel_2g_fitted asbuilt_default asbuilt_default_fitted \
         asbuilt_collab_drift asbuilt_collab_drift_fitted \
         collab_fig5 collab_fig5_fitted collab_fig5_asbuilt collab_fig5_asbuilt_fitted; do
  "$RAPR" run "$SC/$s.yaml" --quiet --out "$OUT/$s" || { echo "$s: an assertion failed"; status=1; }
done
# Summary (python3 reads the metrics.json files).
python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
keys = [("tracking_error_max_m", 1e3, "track max mm"), ("orientation_error_max_deg", 1, "orient max deg"),
        ("peak_linear_accel_mps2", 1, "accel m/s^2"), ("max_tilt_reached_deg", 1, "tilt deg"),
        ("max_torsion_reached_deg", 1, "torsion deg"), ("hold_orientation_error_max_deg", 1, "hold orient deg"),
        ("drift_max_m", 1e3, "drift mm"), ("drift_rotation_max_deg", 1, "drift deg")]
print("| run | " + " | ".join(k[2] for k in keys) + " |")
print("|---" * (len(keys) + 1) + "|")
for d in sorted(os.listdir(out)):
    f = os.path.join(out, d, "metrics.json")
    if d.startswith("excite") or not os.path.exists(f):
        continue
    m = json.load(open(f))
    m = m.get("metrics", m)
    print("| " + d + " | " + " | ".join("%.3g" % (m[k] * s) if k in m else "-" for k, s, _ in keys) + " |")
PY
exit $status
