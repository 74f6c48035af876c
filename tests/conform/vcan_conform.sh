#!/bin/sh
# Runs inside the vcan guest (hil/vcan-guest/run): `rapr node` and `rapr conform` as two processes
# over socketcan:vcan0 (CAN FD, MTU 72). Usage: vcan_conform.sh /path/to/rapr. Exit 0 only when the
# suite passed, the table was printed, CAN FD frames crossed the bus and the node exited cleanly.
RAPR=$1
fails=0
check() {  # check NAME CONDITION-RESULT
  if [ "$2" = 0 ]; then echo "CHECK PASS $1"; else echo "CHECK FAIL $1"; fails=$((fails + 1)); fi
}
ip link show vcan0
t0=$(cut -d' ' -f1 /proc/uptime)
# candump sees node 5's TPDO1 (remapped to 12 B and 64 B FD by the suite): an independent witness.
candump -L -n 4 vcan0,185:7FF > /tmp/tpdo.log 2>&1 &
dpid=$!
"$RAPR" node --bus socketcan:vcan0 --node 5 2> /tmp/node.log &
npid=$!
"$RAPR" conform --bus socketcan:vcan0 --node 5 --stop-node > /tmp/conform.log 2>&1
crc=$?
cat /tmp/conform.log
wait $npid
nrc=$?
cat /tmp/node.log
kill $dpid 2>/dev/null
wait $dpid 2>/dev/null
t1=$(cut -d' ' -f1 /proc/uptime)
echo "candump -L vcan0,185:7FF (first 4):"
cat /tmp/tpdo.log
check "rapr conform --bus socketcan:vcan0 --node 5 exits 0" $crc
grep -Eq "^([0-9]+)/\1 checks passed" /tmp/conform.log
check "the table says every check passed" $?
grep -Eq "link +every step marker acknowledged \(socketcan:vcan0\) +ok" /tmp/conform.log
check "the lockstep link held over vcan0" $?
grep -Eq "frames from the node \([1-9][0-9]* CAN FD\)" /tmp/conform.log
check "CAN FD frames from the node" $?
grep -Eq "vcan0 185##[0-9A-F]{25}" /tmp/tpdo.log
check "candump shows node 5's TPDO1 as a CAN FD frame of >= 12 bytes" $?
check "rapr node exits 0 when the tester stops it" $nrc
echo "conform over vcan took $(awk -v a=$t0 -v b=$t1 'BEGIN{print b-a}') s"
echo "vcan conform checks: $fails failed"
[ $fails = 0 ]
