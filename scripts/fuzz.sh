#!/usr/bin/env bash
# Builds the drives libFuzzer target with clang (its own build dir) and runs it for a bounded time.
# Usage: scripts/fuzz.sh [SECONDS]   (default 60; env FUZZ_BUILD_DIR, FUZZ_JOBS)
# Debian 12 ships libFuzzer (libfuzzer-14-dev) but not the sanitizer runtimes, so the target is built
# with coverage instrumentation and UBSan in trap mode (no runtime needed); a crash, trap, leak of the
# time budget per input (-timeout) or a failed invariant (__builtin_trap) fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_BUDGET=${1:-60}
BUILD=${FUZZ_BUILD_DIR:-build-fuzz}
JOBS=${FUZZ_JOBS:-2}
CXX=${FUZZ_CXX:-clang++-14}
LIBFUZZER=${LIBFUZZER:-/usr/lib/llvm-14/lib/libFuzzer.a}
command -v "$CXX" >/dev/null || { echo "fuzz: $CXX not found (apt install clang)" >&2; exit 3; }
[[ -f "$LIBFUZZER" ]] || { echo "fuzz: $LIBFUZZER not found (apt install libfuzzer-14-dev)" >&2; exit 3; }
mkdir -p "$BUILD/obj" "$BUILD/corpus" "$BUILD/artifacts"
FLAGS=(-std=c++17 -O1 -g -I. -fsanitize=fuzzer-no-link -fsanitize=undefined
       -fsanitize-trap=undefined -fno-sanitize=vptr,function -D_GLIBCXX_ASSERTIONS)
SRCS=(drives/canopen/od.cc drives/canopen/nmt.cc drives/canopen/sync.cc drives/canopen/emcy.cc
      drives/canopen/heartbeat.cc drives/canopen/sdo_server.cc drives/canopen/sdo_client.cc
      drives/canopen/pdo.cc drives/canopen/memory_bus.cc drives/cia402/state_machine.cc
      drives/sgd7s/motor_model.cc drives/sgd7s/sgd7s_node.cc drives/master/master.cc
      drives/fuzz/fuzz_drive.cc)
OBJS=()
pids=()
for s in "${SRCS[@]}"; do
  o="$BUILD/obj/$(echo "$s" | tr / _).o"
  OBJS+=("$o")
  if [[ ! -f "$o" || "$s" -nt "$o" || -n "$(find drives -name '*.h' -newer "$o" -print -quit)" ]]; then
    "$CXX" "${FLAGS[@]}" -c "$s" -o "$o" &
    pids+=($!)
    if (( ${#pids[@]} >= JOBS )); then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
  fi
done
for p in "${pids[@]}"; do wait "$p"; done
# Link without -fsanitize (the driver would ask for runtimes Debian does not ship).
"$CXX" "${OBJS[@]}" "$LIBFUZZER" -lpthread -o "$BUILD/fuzz_drive"
echo "fuzz: running $BUILD/fuzz_drive for ${SECONDS_BUDGET}s"
"$BUILD/fuzz_drive" -max_total_time="$SECONDS_BUDGET" -timeout=10 -max_len=4096 \
  -artifact_prefix="$BUILD/artifacts/" -print_final_stats=1 "$BUILD/corpus"
