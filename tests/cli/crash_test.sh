#!/usr/bin/env bash
# Crash safety through the `rapr` binary:
#  1. kill -9 in the middle of `rapr run`: `rapr metrics` reads the log (whole rows, from tick 1,
#     a multiple of the 200-row flush) and writes the metrics the run could not.
#  2. a full disk in the middle of a run (RLIMIT_FSIZE: the log stops growing at 1 MiB): exit 3,
#     a message naming the log, the rows written and the cause; the log is readable up to there.
#  3. a log that cannot be written at all (/dev/full): exit 3 naming the file.
# Usage: crash_test.sh RAPR SCENARIO
set -u
RAPR=$1 SCENARIO=$2
fail() { echo "FAIL: $*"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# 1. kill -9
out=$work/killed
"$RAPR" run "$SCENARIO" --out "$out" --quiet > "$out.stdout" 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  [[ -f $out/log.csv ]] && (( $(wc -l < "$out/log.csv") > 2000 )) && break
  sleep 0.05
done
kill -9 "$pid"
wait "$pid"
rc=$?
(( rc == 137 )) || fail "kill -9: exit $rc, expected 137 (SIGKILL)"
[[ ! -f $out/metrics.json ]] || fail "kill -9: the run wrote metrics.json (it was not killed mid-run)"
timeout 120 "$RAPR" metrics "$out" > "$work/m.txt" 2>&1
rc=$?
cat "$work/m.txt" | head -5
(( rc == 0 )) || fail "rapr metrics on the killed run: exit $rc"
rows=$(sed -n 's/.*(\([0-9]*\) rows).*/\1/p' "$work/m.txt")
[[ -n $rows ]] && (( rows >= 2000 )) || fail "rapr metrics read '$rows' rows"
(( rows % 200 == 0 )) || grep -q "torn final row" "$work/m.txt" ||
  fail "$rows rows: not a whole number of 200-row flushes and no torn-row warning"
last=$(tail -n 1 "$out/log.csv" | cut -d, -f2)
grep -q '"from_log": true' "$out/metrics.json" || fail "no metrics.json from the log"
echo "kill -9: $rows rows read (last whole tick ${last:-?}), metrics recomputed"

# 2. full disk (the file-size limit; SIGXFSZ ignored so that write() fails with EFBIG)
out=$work/full
mkdir -p "$out"
( trap '' XFSZ; ulimit -f 1024; exec "$RAPR" run "$SCENARIO" --out "$out" --quiet ) \
  > "$out.stdout" 2> "$out.stderr"
rc=$?
cat "$out.stderr"
(( rc == 3 )) || fail "full disk: exit $rc, expected 3"
grep -Eq "$out/log.csv: write failed after [0-9]+ rows: File too large" "$out.stderr" ||
  fail "full disk: the message does not name the log, the rows and the cause"
written=$(sed -n 's/.*write failed after \([0-9]*\) rows.*/\1/p' "$out.stderr")
size=$(stat -c %s "$out/log.csv")
(( size == 1048576 )) || fail "full disk: log.csv is $size bytes, the limit is 1048576"
timeout 120 "$RAPR" metrics "$out" > "$work/f.txt" 2>&1
rc=$?
head -3 "$work/f.txt"
(( rc == 0 )) || fail "rapr metrics on the full-disk log: exit $rc"
rows=$(sed -n 's/.*(\([0-9]*\) rows).*/\1/p' "$work/f.txt")
(( rows >= written && rows < written + 200 )) ||
  fail "full disk: $rows rows read, the run reported $written written"
echo "full disk: exit 3, $written rows reported written, $rows whole rows read from $size bytes"

# 3. a log that cannot be written at all
out=$work/devfull
mkdir -p "$out"
ln -s /dev/full "$out/log.csv"
"$RAPR" run "$SCENARIO" --out "$out" --quiet > /dev/null 2> "$out.stderr"
rc=$?
cat "$out.stderr"
(( rc == 3 )) || fail "/dev/full: exit $rc, expected 3"
grep -q "$out/log.csv" "$out.stderr" || fail "/dev/full: the message does not name the log"
echo "ok"
