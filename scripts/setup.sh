#!/usr/bin/env bash
# Installs exactly the Debian 12 packages rapr-bench needs. Idempotent: a no-op when all are present.
# Usage: scripts/setup.sh [--with-vcan-guest]
set -euo pipefail
# libqhull-dev: libmujoco-dev's CMake config names /usr/include/libqhull_r in its include dirs.
PKGS=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libmujoco-dev libqhull-dev libceres-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev catch2
  cyclonedds-dev cyclonedds-tools libosmesa6-dev
  can-utils iproute2 clang libfuzzer-14-dev libclang-rt-14-dev llvm-14
  libzstd-dev zstd valgrind
  libpng-dev chromium ffmpeg
  python3 python3-distributed python3-numpy python3-scipy python3-pandas python3-matplotlib python3-yaml
)
# valgrind: tests/drives/callgrind_cycle.sh (instructions per CANopen cycle, issue 13).
# python3-*: `rapr sweep` (scripts/rapr-sweep, hil/sweep): Dask distributed, the analysis and its plots.
# libclang-rt-14-dev: clang-14's ASan/UBSan/TSan runtimes (scripts/sanitize.sh, scripts/fuzz.sh: both
# use clang-14, so that one ASan build serves the tests and libFuzzer);
# llvm-14: llvm-symbolizer-14, the source lines in sanitizer reports.
# libpng-dev: PNG files of hil/render. chromium: the image test opens the HTML report headless.
# ffmpeg: `rapr report --video` / `rapr run --video` (optional at run time; a message names it).
# The QEMU guest that runs the real SocketCAN tests (hil/vcan-guest/run). python3-can: the
# independent CANopen master of the external-master test (tests/extmaster, copied into the guest).
GUEST_PKGS=(qemu-system-x86 busybox-static cpio python3-can)
if [[ "${1:-}" == "--with-vcan-guest" || "${RAPR_WITH_VCAN_GUEST:-0}" == "1" ]]; then
  PKGS+=("${GUEST_PKGS[@]}")
fi
missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if (( ${#missing[@]} == 0 )); then
  echo "setup: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
