#!/usr/bin/env bash
# `rapr metrics RUN_DIR` recomputes a run's metrics from its log alone and agrees with the run's
# own metrics.json: teach/replay (collaborative teach with an operator, then task-mode replay) with
# an exact log and the virtual wall with the default compact log. The metrics that need the
# platform's twist or acceleration (not in the log) must be reported as not recomputable.
# Usage: metrics_agree.sh RAPR SOURCE_DIR
set -u
RAPR=$1 SRC=$2
fail() { echo "FAIL: $*"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for c in "teach_replay --log-exact" "virtual_wall"; do
  set -- $c
  name=$1
  shift
  "$RAPR" run "$SRC/scenes/scenarios/$name.yaml" --out "$work/$name" --quiet "$@" > /dev/null ||
    fail "$name: rapr run failed"
  timeout 120 "$RAPR" metrics "$work/$name" > "$work/$name.txt" 2>&1
  rc=$?
  cat "$work/$name.txt"
  (( rc == 0 )) || fail "$name: rapr metrics exit $rc"
  grep -q "every recomputed metric agrees" "$work/$name.txt" || fail "$name: no agreement line"
  n=$(grep -c " agrees$" "$work/$name.txt")
  (( n >= 15 )) || fail "$name: only $n metrics compared"
  grep -q "passivity_excess_J .*not recomputable" "$work/$name.txt" ||
    fail "$name: passivity_excess_J not reported as not recomputable"
  grep -q '"agree": true' "$work/$name/metrics_from_log.json" || fail "$name: metrics_from_log.json"
done
echo ok
