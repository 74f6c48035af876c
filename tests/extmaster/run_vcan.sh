#!/bin/sh
# Host side of the external-master vcan test (ctest split.vcan.extmaster, label vcan):
#   run_vcan.sh RAPR SOURCE_DIR WORK_DIR
# Computes the gravity-compensating CST torques at home on the host with `rapr model` (joint side
# N m -> motor side / belt ratio -> per mille of the rated torque, from the robot file), then
# boots the QEMU guest with python3 + python3-can (hil/vcan-guest/run --include-python) and runs
# tests/extmaster/guest_extmaster.sh there. Exit 77 (SKIPPED) when the guest cannot boot.
set -u
RAPR=$1 SRC=$2 WORK=$3
PY=/usr/bin/python3
[ -x $PY ] && $PY -c "import can" 2>/dev/null ||
  { echo "extmaster: SKIPPED: Debian's python3-can is not installed (scripts/setup.sh)"; exit 77; }
ROBOT=$SRC/scenes/robot/rapr9.yaml
TORQ=$(echo '{"pose": {"position_m": [0, 0, 0.52], "quaternion_wxyz": [1, 0, 0, 0]}}' |
  "$RAPR" model --robot "$ROBOT" | $PY -c '
import json, re, sys
tau = json.load(sys.stdin)["tau"]
text = open(sys.argv[1]).read()
belt = float(re.search(r"belt_ratio_unitless:\s*([0-9.eE+-]+)", text).group(1))
rated = float(re.search(r"motor_rated_torque_Nm:\s*([0-9.eE+-]+)", text).group(1))
print(",".join(str(round(t / belt / rated * 1000)) for t in tau))' "$ROBOT") ||
  { echo "extmaster: rapr model failed"; exit 1; }
echo "extmaster: gravity torques at home (per mille of rated, motor side): $TORQ"
exec "$SRC/hil/vcan-guest/run" --work-dir "$WORK" --include-python --timeout 900 \
  --include "$RAPR" --include "$SRC/tests/extmaster/ext_master.py" \
  --include "$SRC/tests/extmaster/guest_extmaster.sh" \
  --include "$SRC/tests/extmaster/hold.yaml" \
  --include "$SRC/scenes/rapr9.xml" --include "$ROBOT" \
  -- /bin/sh "$SRC/tests/extmaster/guest_extmaster.sh" "$RAPR" "$SRC/tests/extmaster/hold.yaml" \
  "$SRC/tests/extmaster/ext_master.py" "$TORQ" 2
