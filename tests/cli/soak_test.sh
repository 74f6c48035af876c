#!/usr/bin/env bash
# Soak: a long collaborative hold (SCENARIO, default tests/cli/soak_hold.yaml: 600 s simulated)
# through `rapr run --log-format csv.zst --log-every 10`. Passes when the run's assertions hold
# (drift, closure error, no fault), the resident memory is flat (VmRSS sampled every 0.5 s: the
# largest sample after the warm-up, the first 10 % of the samples, exceeds the warm-up's last by
# less than 1 MiB) and the log is within its stated size (BYTES_PER_ROW_MAX per logged row, README
# "Crash safety and soak"). Prints the figures.
# Usage: soak_test.sh RAPR SCENARIO [OUT_DIR]
set -u
RAPR=$1 SCENARIO=$2
BYTES_PER_ROW_MAX=${BYTES_PER_ROW_MAX:-160}
fail() { echo "FAIL: $*"; exit 1; }
out=${3:-$(mktemp -d)}
mkdir -p "$out"
t0=$(date +%s)
"$RAPR" run "$SCENARIO" --out "$out" --quiet --log-format csv.zst --log-every 10 \
  > "$out/stdout.txt" 2> "$out/stderr.txt" &
pid=$!
samples=()
while kill -0 "$pid" 2> /dev/null; do
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2> /dev/null)
  [[ -n $rss ]] && samples+=("$rss")
  sleep 0.5
done
wait "$pid"
rc=$?
wall=$(( $(date +%s) - t0 ))
cat "$out/stdout.txt" | grep -E "ticks|closure|drift|assert|fault"
(( rc == 0 )) || { cat "$out/stderr.txt"; fail "rapr run exit $rc"; }
n=${#samples[@]}
(( n >= 20 )) || fail "only $n RSS samples (the run was too short to judge)"
warm=$(( n / 10 ))
base=${samples[$warm]}
max=$base
first=${samples[0]}
for (( i = warm; i < n; i++ )); do (( samples[i] > max )) && max=${samples[i]}; done
last=${samples[$((n - 1))]}
growth=$(( max - base ))
rows=$(zstd -dc "$out/log.csv.zst" | wc -l)
rows=$(( rows - 1 ))
bytes=$(stat -c %s "$out/log.csv.zst")
ticks=$(sed -n 's/.*: \([0-9]*\) ticks.*/\1/p' "$out/stdout.txt")
echo "soak: $ticks ticks in $wall s wall; RSS first $first kB, after warm-up $base kB, max $max kB," \
     "last $last kB (growth $growth kB over $n samples); log $rows rows, $bytes bytes" \
     "($(( bytes / (rows > 0 ? rows : 1) )) B/row)"
(( growth < 1024 )) || fail "resident memory grew by $growth kB after the warm-up"
(( rows == (ticks + 9) / 10 )) || fail "log has $rows rows, expected $(( (ticks + 9) / 10 ))"
(( bytes <= rows * BYTES_PER_ROW_MAX )) || fail "log $bytes bytes > $BYTES_PER_ROW_MAX B/row"
echo "ok"
