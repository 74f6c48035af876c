#!/usr/bin/env bash
# Builds rapr-bench under sanitizers with clang-14, each in its own build folder, and runs the tests
# that need them (the compiler, flags and runtime options: scripts/sanitizers/config.sh).
#
#   asan: ASan+UBSan (every UBSan report fatal, LSan on), -O1 -g1, build-asan/. Builds the test
#         binaries, `rapr` and the six fuzz targets (one build: the libraries carry libFuzzer's
#         coverage hooks too) and runs ctest -L 'unit|scenario' minus the renderer's tests
#         (OSMesa and chromium are not ours and are 10x slower under ASan) and minus the
#         multi-process DDS/vcan cases (label dds/vcan: TSan's job, QEMU).
#   tsan: TSan, -O1 -g1, build-tsan/. Builds test_split, test_bus and `rapr` and runs the threaded
#         tests: the split pair (split.*: in-process threads and two processes), the DDS transport
#         (bus.dds.*, split.dds.*: Cyclone's receive threads), the in-process transport and the
#         real-time pacing run.
#   ci:   what .ci/run calls: the subset chosen by measurement to fit CI's budget (see run_ci).
#
# Measured (CCACHE_DISABLE=1, this 2-core machine under load 11-16, so CPU seconds are the figure
# that transfers; CPU/2 = the idle 2-core estimate; README "Sanitizers and fuzzing" has the table):
# the ASan build of the libraries, the four ci test binaries and the six fuzzers ~690 CPU s
# (~6 min), their tests ~47 CPU s, the TSan build ~480 CPU s (test_bus alone ~250), its tests ~5 CPU s
# (30 s of DDS waits); the rest of `asan` (`rapr` and the binaries needing it) ~500 CPU s more plus
# the 27 scenario runs at ~3x: too much for CI's 30 min next to the 11-min test stage, so by hand.
#
# Usage: scripts/sanitize.sh [ci|asan|tsan|all] (default all). Env: ASAN_BUILD_DIR, TSAN_BUILD_DIR,
# SANITIZE_JOBS (default nproc), SANITIZE_CI_TSAN (full|bus, see run_ci). Exit status: non-zero
# when a build fails or a test (or a sanitizer report, which fails its test) fails.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=sanitizers/config.sh
source scripts/sanitizers/config.sh
WHAT=${1:-all}
JOBS=${SANITIZE_JOBS:-$(nproc)}
ASAN_DIR=${ASAN_BUILD_DIR:-build-asan}
TSAN_DIR=${TSAN_BUILD_DIR:-build-tsan}
san_check_tools

timed() {  # NAME CMD...: runs CMD and prints its wall time
  local name=$1 t0=$SECONDS rc=0
  shift
  "$@" || rc=$?
  echo "sanitize: $name took $((SECONDS - t0)) s (exit $rc)"
  return $rc
}

# Every binary the unit and scenario tests run (the renderer's excepted), and the fuzz targets.
ASAN_TARGETS=(rapr rapr_plugin test_robot test_control test_scene drives_tests test_bus test_plugin
  test_sim test_split test_conform test_fit test_cli
  fuzz_drive fuzz_robot_yaml fuzz_scenario_yaml fuzz_bus_config fuzz_log_reader fuzz_model_json)
ASAN_TESTS=(-L 'unit|scenario' -LE 'image|dds|vcan' -E '^render\.')
TSAN_TARGETS=(rapr rapr_plugin test_split test_bus)

build_asan() {
  configure_asan "$ASAN_DIR"
  timed "asan build" cmake --build "$ASAN_DIR" -j"$JOBS" --target "${ASAN_TARGETS[@]}"
}

run_asan() {
  build_asan
  export_asan_options
  (cd "$ASAN_DIR" && timed "asan tests" ctest --output-on-failure -j"$JOBS" --timeout 900 \
    "${ASAN_TESTS[@]}")
}

# The TSan run: the test binaries directly (Catch tags, not ctest names), the allocation-counting
# cases ([alloc]) left out (under TSan the counters are off: tests/common/alloc_counter.cc).
tsan_tests() {  # WHICH: full | ci
  export_tsan_options
  export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$PWD/hil/bus/cyclonedds-loopback.xml}
  local rc=0
  timed "tsan test_bus" "$TSAN_DIR/tests/bus/test_bus" '[inproc]~[alloc],[dds]~[alloc],[fault]~[alloc]' \
    --reporter compact || rc=1
  if [[ $1 == full ]]; then
    timed "tsan test_split" "$TSAN_DIR/tests/split/test_split" '~[vcan]~[alloc]' --reporter compact || rc=1
    (cd "$TSAN_DIR" && timed "tsan realtime run" ctest --output-on-failure \
      -R '^scenario\.realtime_run_reports_timing$') || rc=1
  fi
  return $rc
}

run_tsan() {
  configure_tsan "$TSAN_DIR"
  timed "tsan build" cmake --build "$TSAN_DIR" -j"$JOBS" --target "${TSAN_TARGETS[@]}"
  tsan_tests full
}

# The CI subset (what .ci/run calls; chosen by measurement, README "Sanitizers and fuzzing"):
#  - ASan+UBSan: the libraries and the test binaries that do not need the `rapr` command (whose
#    ASan build, with the binaries needing it, is ~40 % of the full one, and the 27 scenario runs
#    under ASan would add ~10 min): the controller over the robot model (test_control), the
#    CANopen drives and master (drives_tests), the transports incl. two Cyclone DDS participants in
#    one process (test_bus), the session, log and fault injection (test_sim); the six fuzz targets
#    are linked from the same build and scripts/fuzz.sh runs them after this.
#  - TSan: everything `tsan` runs (test_bus's threaded cases, the split pair in threads and as two
#    processes over DDS, the real-time run): its build (rapr included) is ~480 CPU s, about half
#    of the ASan one. SANITIZE_CI_TSAN=bus keeps only test_bus (~230 CPU s less).
CI_ASAN_TARGETS=(test_control drives_tests test_bus test_sim
  fuzz_drive fuzz_robot_yaml fuzz_scenario_yaml fuzz_bus_config fuzz_log_reader fuzz_model_json)
run_ci() {
  local rc=0
  configure_asan "$ASAN_DIR"
  timed "asan build (ci)" cmake --build "$ASAN_DIR" -j"$JOBS" --target "${CI_ASAN_TARGETS[@]}"
  export_asan_options
  export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$PWD/hil/bus/cyclonedds-loopback.xml}
  local b
  for b in control/test_control drives/drives_tests bus/test_bus sim/test_sim; do
    timed "asan $b" "$ASAN_DIR/tests/$b" '~[vcan]~[guest]~[.]' --reporter compact | tail -n 4 ||
      rc=1
  done
  configure_tsan "$TSAN_DIR"
  if [[ ${SANITIZE_CI_TSAN:-full} == bus ]]; then
    timed "tsan build (ci)" cmake --build "$TSAN_DIR" -j"$JOBS" --target test_bus
    tsan_tests ci || rc=1
  else
    timed "tsan build (ci)" cmake --build "$TSAN_DIR" -j"$JOBS" --target "${TSAN_TARGETS[@]}"
    tsan_tests full || rc=1
  fi
  return $rc
}

case "$WHAT" in
  ci) run_ci ;;
  asan) run_asan ;;
  tsan) run_tsan ;;
  all) run_asan; run_tsan ;;
  build-asan) build_asan ;;
  *) echo "usage: scripts/sanitize.sh [ci|asan|tsan|all]" >&2; exit 2 ;;
esac
