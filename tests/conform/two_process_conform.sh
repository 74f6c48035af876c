#!/bin/sh
# `rapr node` and `rapr conform` as two processes over BUS. Usage: two_process_conform.sh RAPR BUS NODE.
# Exit 0 only when the suite passed over the bus and the node exited cleanly when stopped.
RAPR=$1 BUS=$2 NODE=$3
out=$(mktemp) nlog=$(mktemp)
"$RAPR" node --bus "$BUS" --node "$NODE" 2> "$nlog" &
npid=$!
"$RAPR" conform --bus "$BUS" --node "$NODE" --stop-node > "$out" 2>&1
crc=$?
tail -n 3 "$out"
wait $npid
nrc=$?
cat "$nlog"
grep -Eq "^([0-9]+)/\1 checks passed" "$out" && grep -q "(another process), lockstep" "$out"
trc=$?
rm -f "$out" "$nlog"
echo "conform rc=$crc, node rc=$nrc, table all passed: $([ $trc = 0 ] && echo yes || echo no)"
[ $crc = 0 ] && [ $nrc = 0 ] && [ $trc = 0 ]
