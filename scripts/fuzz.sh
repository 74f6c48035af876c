#!/usr/bin/env bash
# Builds the libFuzzer targets (hil/fuzz: clang-14, ASan + UBSan with every UBSan report fatal,
# libFuzzer coverage) in the ASan build folder that scripts/sanitize.sh also uses (one build serves
# the ASan test suite and the fuzzers: scripts/sanitizers/config.sh), and runs each for a bounded
# time from its committed seed corpus (hil/fuzz/corpus/TARGET, drives/fuzz/corpus). A crash, a
# sanitizer report, an input slower than -timeout, an unexpected exception or a failed invariant
# (abort, __builtin_trap) fails the run and leaves the input in $BUILD/fuzz-artifacts/.
#
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (default 20 s, every target)
# Env: FUZZ_BUILD_DIR (default build-asan, as ASAN_BUILD_DIR of scripts/sanitize.sh), FUZZ_JOBS
# (build jobs, default nproc). Targets: fuzz_drive fuzz_robot_yaml fuzz_scenario_yaml
# fuzz_bus_config fuzz_model_json fuzz_log_reader. Runtimes: libclang-rt-14-dev (ASan/UBSan),
# libfuzzer-14-dev.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_BUDGET=${1:-20}
shift || true
ALL=(fuzz_drive fuzz_robot_yaml fuzz_scenario_yaml fuzz_bus_config fuzz_model_json fuzz_log_reader)
TARGETS=("$@")
(( ${#TARGETS[@]} )) || TARGETS=("${ALL[@]}")
BUILD=${FUZZ_BUILD_DIR:-${ASAN_BUILD_DIR:-build-asan}}
JOBS=${FUZZ_JOBS:-$(nproc)}
# shellcheck source=sanitizers/config.sh
source scripts/sanitizers/config.sh
san_check_tools
[[ -f /usr/lib/llvm-14/lib/libFuzzer.a ]] ||
  { echo "fuzz: libFuzzer not found (apt install libfuzzer-14-dev)" >&2; exit 3; }
t0=$SECONDS
configure_asan "$BUILD"
cmake --build "$BUILD" -j"$JOBS" --target "${TARGETS[@]}" | tail -n 1
echo "fuzz: build took $((SECONDS - t0)) s"
export_asan_options
failed=()
for t in "${TARGETS[@]}"; do
  seeds=hil/fuzz/corpus/${t#fuzz_}
  [[ $t == fuzz_drive ]] && seeds=drives/fuzz/corpus
  mkdir -p "$BUILD/fuzz-corpus/$t" "$BUILD/fuzz-artifacts/$t"
  echo "fuzz: $t for ${SECONDS_BUDGET}s (seeds $seeds)"
  # Working corpus first (libFuzzer adds to it), then the committed seeds (read only).
  if ! "$BUILD/hil/fuzz/$t" -max_total_time="$SECONDS_BUDGET" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -artifact_prefix="$BUILD/fuzz-artifacts/$t/" -print_final_stats=1 \
      "$BUILD/fuzz-corpus/$t" "$seeds" >"$BUILD/fuzz-$t.log" 2>&1; then
    failed+=("$t")
    tail -n 40 "$BUILD/fuzz-$t.log"
  fi
  grep -E '^stat::number_of_executed_units|^stat::new_units_added' "$BUILD/fuzz-$t.log" | tr '\n' ' '
  echo
done
if (( ${#failed[@]} )); then
  echo "fuzz: FAILED: ${failed[*]} (inputs in $BUILD/fuzz-artifacts/)" >&2
  exit 1
fi
echo "fuzz: every target ran ${SECONDS_BUDGET}s without a finding"
