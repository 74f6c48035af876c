# Sourced by scripts/sanitize.sh and scripts/fuzz.sh: how the sanitizer build folders are configured
# and the runtime options of their binaries. Both scripts configure build-asan the same way, so the
# one ASan+UBSan build serves the test suite and the fuzzers.
#
# Compiler: clang-14 (libclang-rt-14-dev): libFuzzer needs clang, and one ASan build then serves
# the tests and the fuzzers. (The start-up abort once blamed on gcc-12's ASan, CHECK
# "tsd_key_inited", came from our malloc interposers: tests/bus/alloc_counter.cc.)
#
# ASan+UBSan: -fsanitize=address,undefined, every UBSan report fatal (-fno-sanitize-recover).
#   -fno-sanitize=vptr,function: the fuzz build's choice, kept so that one build serves both
#   (vptr/function need the RTTI of every polymorphic type crossing a library boundary; yaml-cpp,
#   Ceres and MuJoCo are not built with clang's UBSan).
#   -fsanitize=fuzzer-no-link: libFuzzer's coverage hooks in every object, so the fuzz targets link
#   against the same libraries; in the test binaries (linked without libFuzzer) the hooks are the
#   sanitizer runtime's weak no-ops.
#   -D_GLIBCXX_ASSERTIONS: libstdc++'s bounds checks (operator[], front/back on empty).
#   -O1 -g1: line tables for the reports at a third of -O0's run time.
# TSan: -fsanitize=thread -O1 -g1. Uninstrumented third-party code (Cyclone DDS's threads, MuJoCo)
#   is invisible to it; scripts/sanitizers/tsan.supp names what is suppressed and why.
SAN_SUPP_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
SAN_CC=${SAN_CC:-clang-14}
SAN_CXX=${SAN_CXX:-clang++-14}
SAN_ASAN_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-sanitize=vptr,function -fno-omit-frame-pointer"
SAN_TSAN_FLAGS="-fsanitize=thread -fno-omit-frame-pointer"

san_check_tools() {
  command -v "$SAN_CXX" >/dev/null || { echo "sanitize: $SAN_CXX not found (apt install clang)" >&2; return 3; }
  ls /usr/lib/llvm-14/lib/clang/14*/lib/linux/libclang_rt.asan-x86_64.a >/dev/null 2>&1 ||
    { echo "sanitize: clang's sanitizer runtimes not found (apt install libclang-rt-14-dev)" >&2; return 3; }
}

san_launcher() {
  if command -v ccache >/dev/null; then
    echo "-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache"
  fi
}

# configure_asan DIR: the ASan+UBSan build (tests and fuzzers).
configure_asan() {
  local f=$SAN_ASAN_FLAGS
  # shellcheck disable=SC2046
  cmake -S . -B "$1" -G Ninja -DCMAKE_BUILD_TYPE=None $(san_launcher) \
    -DCMAKE_C_COMPILER="$SAN_CC" -DCMAKE_CXX_COMPILER="$SAN_CXX" \
    -DCMAKE_C_FLAGS="-O1 -g1 $f -fsanitize=fuzzer-no-link" \
    -DCMAKE_CXX_FLAGS="-O1 -g1 $f -fsanitize=fuzzer-no-link -D_GLIBCXX_ASSERTIONS" \
    -DCMAKE_EXE_LINKER_FLAGS="$f" -DCMAKE_SHARED_LINKER_FLAGS="$f" -DRAPR_BUILD_FUZZERS=ON >/dev/null
}

# configure_tsan DIR
configure_tsan() {
  local f=$SAN_TSAN_FLAGS
  # shellcheck disable=SC2046
  cmake -S . -B "$1" -G Ninja -DCMAKE_BUILD_TYPE=None $(san_launcher) \
    -DCMAKE_C_COMPILER="$SAN_CC" -DCMAKE_CXX_COMPILER="$SAN_CXX" \
    -DCMAKE_C_FLAGS="-O1 -g1 $f" -DCMAKE_CXX_FLAGS="-O1 -g1 $f" \
    -DCMAKE_EXE_LINKER_FLAGS="$f" -DCMAKE_SHARED_LINKER_FLAGS="$f" >/dev/null
}

# Runtime options (exported; child processes the tests start inherit them).
export_asan_options() {
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=0:check_initialization_order=1"
  export LSAN_OPTIONS="suppressions=$SAN_SUPP_DIR/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$SAN_SUPP_DIR/ubsan.supp"
  if command -v llvm-symbolizer-14 >/dev/null; then
    export ASAN_SYMBOLIZER_PATH=$(command -v llvm-symbolizer-14)
  fi
}

export_tsan_options() {
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:history_size=4:suppressions=$SAN_SUPP_DIR/tsan.supp"
  if command -v llvm-symbolizer-14 >/dev/null; then
    export TSAN_SYMBOLIZER_PATH=$(command -v llvm-symbolizer-14)
  fi
}
