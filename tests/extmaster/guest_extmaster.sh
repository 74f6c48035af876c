#!/bin/sh
# Runs inside the vcan guest (hil/vcan-guest/run --include-python): an independent CANopen master
# (tests/extmaster/ext_master.py, python3-can on SocketCAN) against `rapr plant` over vcan0..2.
#   guest_extmaster.sh RAPR SCENARIO EXT_MASTER_PY TORQUES HOLD_S
# 1. --clock sync: boot, walk, gravity torques for HOLD_S of SYNC time, quick stop, NMT stop; the
#    platform holds; the run's log equals the replay of its commands through the in-process path
#    (`rapr split replay`, our master on a MemoryBus) to 1e-9.
# 2. --clock wall: the same master against the real-time plant (0.25 s hold; the guest runs
#    under TCG, so the timing figures are the emulator's): the run completes, figures printed.
# Exit code 0 only when every check passed.
RAPR=$1 SCEN=$2 PY=$3 TORQ=$4 HOLD=$5
OUT=/tmp/extmaster
mkdir -p $OUT
fails=0
check() {  # check NAME RESULT
  if [ "$2" = 0 ]; then echo "CHECK PASS $1"; else echo "CHECK FAIL $1"; fails=$((fails + 1)); fi
}
B="--bus socketcan:vcan0 --bus socketcan:vcan1 --bus socketcan:vcan2"
t0=$(cut -d' ' -f1 /proc/uptime)
# shellcheck disable=SC2086
"$RAPR" plant --clock sync --pdo-profile classic $B --start-timeout-ms 200000 \
  --peer-timeout-ms 60000 --out $OUT/sync "$SCEN" > $OUT/plant-sync.log 2>&1 &
ppid=$!
sleep 1
/usr/bin/python3 "$PY" --torques "$TORQ" --hold-s "$HOLD" --timeout-s 30
mrc=$?
check "ext_master.py (sync clock): boot, walk, hold, quick stop" $mrc
[ $mrc = 0 ] || kill $ppid  # a master that failed leaves the plant waiting
wait $ppid
check "rapr plant --clock sync exits 0 after the master's NMT Stop" $?
cat $OUT/plant-sync.log
t1=$(cut -d' ' -f1 /proc/uptime)
echo "sync run took $(awk -v a=$t0 -v b=$t1 'BEGIN{print b-a}') s in the guest"
"$RAPR" split replay "$SCEN" $OUT/sync/commands.csv --pdo-profile classic --out $OUT/replay
check "rapr split replay of the run's commands" $?
"$RAPR" split compare $OUT/sync/plant.csv $OUT/replay/plant.csv --tolerance 1e-9 --prefix
check "the run's log equals the in-process replay to 1e-9" $?
grep -E '"platform_drift|"ticks' $OUT/sync/metrics.json
# The platform holds while the master keeps all nine enabled: < 1 mm from where it started.
d=$(sed -n 's/.*"platform_drift_max_all_enabled_m": \([^,]*\),*/\1/p' $OUT/sync/metrics.json)
n=$(sed -n 's/.*"ticks_all_enabled": \([^,]*\),*/\1/p' $OUT/sync/metrics.json)
awk -v d="$d" -v n="$n" 'BEGIN { exit !(d != "" && d < 0.001 && n >= 4000) }'
check "the platform holds (drift $d m over $n ticks with all drives enabled)" $?

# Wall clock (demonstration under TCG): no SYNC monitoring (0x1006 = 0), a short hold.
"$RAPR" plant --clock wall --pdo-profile classic $B --start-timeout-ms 200000 \
  --out $OUT/wall "$SCEN" > $OUT/plant-wall.log 2>&1 &
ppid=$!
sleep 1
/usr/bin/python3 "$PY" --torques "$TORQ" --hold-s 0.25 --sync-monitor-us 0 --timeout-s 30
wrc=$?
[ $wrc = 0 ] || kill $ppid
wait $ppid
prc=$?
cat $OUT/plant-wall.log
echo "wall clock: ext_master.py exit $wrc (not asserted: TCG cannot keep 2 kHz)"
check "rapr plant --clock wall ends cleanly on the master's NMT Stop" $prc
grep -A12 '"realtime"' $OUT/wall/metrics.json
echo "extmaster checks: $fails failed"
[ $fails = 0 ]
