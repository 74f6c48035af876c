#!/usr/bin/env bash
# An interrupted run (SIGINT, then SIGTERM) stops cleanly, exits 130, says where the log is, and
# leaves a CSV whose every row is complete.
set -u
RAPR=$1
SCENARIO=$2
for sig in INT TERM; do
  out=$(mktemp -d)
  "$RAPR" run "$SCENARIO" --out "$out" --quiet > "$out/stdout" 2> "$out/stderr" &
  pid=$!
  # Wait for the log to have some rows, then interrupt.
  for _ in $(seq 1 200); do
    [ -f "$out/log.csv" ] && [ "$(wc -l < "$out/log.csv")" -gt 500 ] && break
    sleep 0.05
  done
  kill -s "$sig" "$pid"
  wait "$pid"
  rc=$?
  [ "$rc" -eq 130 ] || { echo "SIG$sig: exit $rc, expected 130"; cat "$out/stderr"; exit 1; }
  grep -q "interrupted" "$out/stderr" || { echo "SIG$sig: no interruption message"; exit 1; }
  grep -q "$out/log.csv" "$out/stderr" || { echo "SIG$sig: message does not name the log"; exit 1; }
  ncols=$(head -1 "$out/log.csv" | awk -F, '{print NF}')
  bad=$(awk -F, -v n="$ncols" 'NF != n' "$out/log.csv" | wc -l)
  rows=$(($(wc -l < "$out/log.csv") - 1))
  [ "$bad" -eq 0 ] || { echo "SIG$sig: $bad incomplete rows"; exit 1; }
  [ "$rows" -gt 500 ] || { echo "SIG$sig: only $rows rows"; exit 1; }
  echo "SIG$sig: exit 130, $rows complete rows of $ncols columns"
  rm -rf "$out"
done
