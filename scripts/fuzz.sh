#!/usr/bin/env bash
# Builds the libFuzzer targets (hil/fuzz/CMakeLists.txt: clang-14, ASan + UBSan with every UBSan
# report fatal, libFuzzer coverage) into their own build folder and runs each for a bounded time
# from its committed seed corpus (hil/fuzz/corpus/TARGET, drives/fuzz/corpus). A crash, a sanitizer
# report, an input slower than -timeout, an unexpected exception or a failed invariant (abort,
# __builtin_trap) fails the run and leaves the input in $BUILD/artifacts/.
#
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (default 20 s, every target)
# Env: FUZZ_BUILD_DIR (default build-fuzz), FUZZ_JOBS (build jobs, default nproc).
# Targets: fuzz_drive fuzz_robot_yaml fuzz_scenario_yaml fuzz_bus_config fuzz_model_json
# fuzz_log_reader. Runtimes: libclang-rt-14-dev (ASan/UBSan), libfuzzer-14-dev.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_BUDGET=${1:-20}
shift || true
ALL=(fuzz_drive fuzz_robot_yaml fuzz_scenario_yaml fuzz_bus_config fuzz_model_json fuzz_log_reader)
TARGETS=("$@")
(( ${#TARGETS[@]} )) || TARGETS=("${ALL[@]}")
BUILD=${FUZZ_BUILD_DIR:-build-fuzz}
JOBS=${FUZZ_JOBS:-$(nproc)}
command -v clang++-14 >/dev/null || { echo "fuzz: clang++-14 not found (apt install clang)" >&2; exit 3; }
[[ -f /usr/lib/llvm-14/lib/libFuzzer.a ]] ||
  { echo "fuzz: libFuzzer not found (apt install libfuzzer-14-dev)" >&2; exit 3; }
ls /usr/lib/llvm-14/lib/clang/14*/lib/linux/libclang_rt.asan-x86_64.a >/dev/null 2>&1 ||
  { echo "fuzz: clang's ASan runtime not found (apt install libclang-rt-14-dev)" >&2; exit 3; }
LAUNCHER=()
if command -v ccache >/dev/null; then
  LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
t0=$SECONDS
cmake -S hil/fuzz -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_C_COMPILER=clang-14 \
  -DCMAKE_CXX_COMPILER=clang++-14 "${LAUNCHER[@]}" >/dev/null
cmake --build "$BUILD" -j"$JOBS" --target "${TARGETS[@]}" | tail -n 1
echo "fuzz: build took $((SECONDS - t0)) s"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
failed=()
for t in "${TARGETS[@]}"; do
  seeds=hil/fuzz/corpus/${t#fuzz_}
  [[ $t == fuzz_drive ]] && seeds=drives/fuzz/corpus
  mkdir -p "$BUILD/corpus/$t" "$BUILD/artifacts/$t"
  echo "fuzz: $t for ${SECONDS_BUDGET}s (seeds $seeds)"
  # Working corpus first (libFuzzer adds to it), then the committed seeds (read only).
  if ! "$BUILD/$t" -max_total_time="$SECONDS_BUDGET" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -artifact_prefix="$BUILD/artifacts/$t/" -print_final_stats=1 \
      "$BUILD/corpus/$t" "$seeds" >"$BUILD/$t.log" 2>&1; then
    failed+=("$t")
    tail -n 40 "$BUILD/$t.log"
  fi
  grep -E '^stat::number_of_executed_units|^stat::new_units_added' "$BUILD/$t.log" | tr '\n' ' '
  echo
done
if (( ${#failed[@]} )); then
  echo "fuzz: FAILED: ${failed[*]} (inputs in $BUILD/artifacts/)" >&2
  exit 1
fi
echo "fuzz: every target ran ${SECONDS_BUDGET}s without a finding"
