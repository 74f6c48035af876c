#!/usr/bin/env bash
# Builds rapr-bench under sanitizers, each in its own build folder, and runs the tests that need them.
#
#   asan: gcc-12, -fsanitize=address,undefined -fno-sanitize-recover=undefined (every UBSan report
#         is fatal), -O1 -g1, build-asan/. Runs ctest -L 'unit|scenario' minus the image/render
#         tests (OSMesa and chromium are not ours and are 10x slower under ASan) and minus the
#         multi-process DDS/vcan cases (label dds/vcan: TSan's job, QEMU).
#   tsan: gcc-12, -fsanitize=thread, -O1 -g1, build-tsan/. Runs the threaded tests: the split pair
#         (split.*, in-process threads and two processes), the DDS transport (bus.dds.*, split.dds.*,
#         Cyclone's receive threads) and the real-time pacing run.
#
# The choice is by measurement (this 2-core shared machine, clean build folders, ccache cold; the
# figures are in README "Sanitizers and fuzzing"): only the targets the chosen tests need are built.
#
# Usage: scripts/sanitize.sh [ci|asan|tsan|all] (default all). Env: ASAN_BUILD_DIR, TSAN_BUILD_DIR,
# SANITIZE_JOBS (default nproc). Exit status: non-zero when a build fails or a test (or a sanitizer
# report, which fails its test) fails.
set -euo pipefail
cd "$(dirname "$0")/.."
WHAT=${1:-all}
JOBS=${SANITIZE_JOBS:-$(nproc)}
ASAN_DIR=${ASAN_BUILD_DIR:-build-asan}
TSAN_DIR=${TSAN_BUILD_DIR:-build-tsan}
LAUNCHER=()
if command -v ccache >/dev/null; then
  LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
SUPP="$PWD/scripts/sanitizers"

configure() {  # DIR FLAGS
  local dir=$1 flags=$2
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=None "${LAUNCHER[@]}" \
    -DCMAKE_C_COMPILER=gcc-12 -DCMAKE_CXX_COMPILER=g++-12 \
    -DCMAKE_C_FLAGS="-O1 -g1 $flags" -DCMAKE_CXX_FLAGS="-O1 -g1 $flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags" >/dev/null
}

timed() {  # NAME CMD...: runs CMD and prints its wall time
  local name=$1 t0=$SECONDS
  shift
  "$@"
  echo "sanitize: $name took $((SECONDS - t0)) s"
}

run_asan() {
  local flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  configure "$ASAN_DIR" "$flags"
  # Everything the unit and scenario tests run, except the renderer's tests.
  timed "asan build" cmake --build "$ASAN_DIR" -j"$JOBS" --target rapr rapr_plugin test_robot \
    test_control test_scene drives_tests test_bus test_plugin test_sim test_split test_conform \
    test_fit test_cli
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=0"
  export LSAN_OPTIONS="suppressions=$SUPP/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
  (cd "$ASAN_DIR" && timed "asan tests" ctest --output-on-failure -j"$JOBS" --timeout 900 \
    -L 'unit|scenario' -LE 'image|dds|vcan' -E '^render\.')
}

run_tsan() {
  configure "$TSAN_DIR" "-fsanitize=thread"
  timed "tsan build" cmake --build "$TSAN_DIR" -j"$JOBS" --target rapr rapr_plugin test_split test_bus
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$SUPP/tsan.supp"
  (cd "$TSAN_DIR" && timed "tsan tests" ctest --output-on-failure -j1 --timeout 900 \
    -R '^(split\.|bus\.dds\.|bus\.inproc|scenario\.realtime_run_reports_timing)' -LE vcan)
}

# The CI subset (what .ci/run calls, measured to fit its budget): ASan+UBSan over the library test
# binaries that do not link Cyclone DDS and do not need the `rapr` binary: the controller (over the
# robot model: kinematics, Jacobians, dynamics) and the CANopen drives and master (fault hooks,
# ideal drive, encoder). test_robot is left out because it depends on `rapr` (its [cli] cases run
# it), whose ASan build alone costs minutes here. Every binary that links libddsc (rapr, test_bus,
# test_conform, test_split) aborts at start-up under gcc-12's ASan, inside ASan's own initialisation
# (CHECK "tsd_key_inited", asan_posix.cpp:124: a dlerror buffer freed while the interceptors are
# installed), so the full `asan` set does not run yet; `tsan` has not run yet either.
run_ci() {
  local flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  configure "$ASAN_DIR" "$flags"
  local bins=(control/test_control drives/drives_tests)
  timed "asan build (ci subset)" cmake --build "$ASAN_DIR" -j"$JOBS" --target test_control \
    drives_tests
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=0"
  export LSAN_OPTIONS="suppressions=$SUPP/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
  local b
  for b in "${bins[@]}"; do
    timed "asan $b" "$ASAN_DIR/tests/$b" '~[dds]' '~[vcan]' '~[guest]' '~[.]' --reporter compact \
      | tail -n 15
  done
}

case "$WHAT" in
  ci) run_ci ;;
  asan) run_asan ;;
  tsan) run_tsan ;;
  all) run_asan; run_tsan ;;
  *) echo "usage: scripts/sanitize.sh [ci|asan|tsan|all]" >&2; exit 2 ;;
esac
