#!/bin/sh
# Runs inside the vcan guest (hil/vcan-guest/run): every [vcan] case of test_bus, then interop with
# can-utils. Usage: vcan_checks.sh /path/to/test_bus. Exit code 0 only when every check passed.
TEST_BUS=$1
fails=0
check() {  # check NAME CONDITION-RESULT
  if [ "$2" = 0 ]; then echo "CHECK PASS $1"; else echo "CHECK FAIL $1"; fails=$((fails + 1)); fi
}
# A classic-MTU interface (vcan defaults to MTU 72) for the "MTU 16" error check.
ip link add dev vcan3 type vcan && ip link set vcan3 mtu 16 && ip link set up vcan3
ip link show vcan0; ip link show vcan3

# 1. Our SocketCAN transport over vcan (bulk, filters, error frames, cycles, no allocation).
t0=$(cut -d' ' -f1 /proc/uptime)
"$TEST_BUS" "[vcan]" --durations yes
check "test_bus [vcan]" $?
t1=$(cut -d' ' -f1 /proc/uptime)
echo "test_bus [vcan] took $(awk -v a=$t0 -v b=$t1 'BEGIN{print b-a}') s"

# 2. can-utils -> our transport: frames from cansend and cangen are received and counted by us.
#    (test_bus [interop-rx] listens on vcan1 and prints "COUNTED n of m ...".)
"$TEST_BUS" "[interop-rx]" > /tmp/rx.log 2>&1 &
rxpid=$!
i=0
while [ ! -f /tmp/rx.ready ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
cansend vcan1 123#DEADBEEF
cansend vcan1 '5A1##1112233445566778899AABBCCDDEEFF00'
cangen vcan1 -I 2A0 -L 8 -D i -g 0 -n 2000 -f -b
cangen vcan1 -I 2A1 -L 4 -D i -g 0 -n 2000
wait $rxpid
rxrc=$?
cat /tmp/rx.log | grep -E "COUNTED|passed|failed" 
check "cansend/cangen frames received by our transport" $rxrc

# 3. our transport -> candump: candump shows the frames we sent (a small number: candump is no counter).
candump -L -n 5 vcan2 > /tmp/dump.log 2>&1 &
dpid=$!
sleep 1
"$TEST_BUS" "[interop-tx]" > /tmp/tx.log 2>&1
txrc=$?
sleep 1
kill $dpid 2>/dev/null
wait $dpid 2>/dev/null
echo "candump -L vcan2:"
cat /tmp/dump.log
check "our transport sent 5 frames" $txrc
grep -q "vcan2 301##[15]" /tmp/dump.log && grep -q "vcan2 305##[15]" /tmp/dump.log
check "candump shows our CAN FD frames (301..305, BRS)" $?
grep -Eq "vcan2 301##[15]0102030405060708090A0B0C\$" /tmp/dump.log
check "candump shows the exact payload of frame 301" $?

echo "vcan checks: $fails failed"
[ $fails = 0 ]
