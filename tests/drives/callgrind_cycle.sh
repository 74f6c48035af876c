#!/bin/sh
# Instructions per CANopen HIL cycle (master + nine SGD7S drives + memory bus), load-independent:
# callgrind over drives_cycle_driver with N1 and N2 cycles; the difference removes boot and setup.
#   tests/drives/callgrind_cycle.sh [BUILD_DIR] [--functions]
# --functions: also the per-cycle instructions of the top functions (self cost).
set -eu
build=${1:-build}
drv="$build/tests/drives/drives_cycle_driver"
[ -x "$drv" ] || { echo "callgrind_cycle.sh: $drv not built (cmake --build $build --target drives_cycle_driver)" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "callgrind_cycle.sh: valgrind missing (apt-get install valgrind)" >&2; exit 2; }
tmp=$(mktemp -d)
n1=2000 n2=6000
# Only the drive system's four per-cycle calls are counted (not the driver's own sin/cos and digest);
# the boot runs through them too (Reset), hence the difference of two lengths.
vg() {
  valgrind --tool=callgrind --callgrind-out-file="$1" \
    --toggle-collect='rapr::drives::CanopenDriveSystem::WriteCommand*' \
    --toggle-collect='rapr::drives::CanopenDriveSystem::ProcessCycle*' \
    --toggle-collect='rapr::drives::CanopenDriveSystem::SampleFeedback*' \
    --toggle-collect='rapr::drives::CanopenDriveSystem::ReadFeedback*' "$drv" "$2" >"$1.txt" 2>/dev/null
}
vg "$tmp/a" $n1
vg "$tmp/b" $n2
ir() { grep '^summary:' "$1" | awk '{print $2}'; }
a=$(ir "$tmp/a") b=$(ir "$tmp/b")
echo "driver: $(cat "$tmp/b.txt")"
awk -v a="$a" -v b="$b" -v n=$((n2 - n1)) 'BEGIN { printf "instructions per cycle: %.0f  (callgrind Ir, (%d - %d) / %d cycles)\n", (b - a) / n, b, a, n }'
if [ "${2:-}" = "--functions" ]; then
  callgrind_annotate --inclusive=no "$tmp/a" >"$tmp/a.ann" 2>/dev/null
  callgrind_annotate --inclusive=no "$tmp/b" >"$tmp/b.ann" 2>/dev/null
  python3 - "$tmp/a.ann" "$tmp/b.ann" $((n2 - n1)) <<'PY'
import re, sys
def load(p):
    d = {}
    for line in open(p):
        if line.startswith('-- Auto-annotated source') or line.startswith('-- User-annotated'): break
        m = re.match(r'\s*([\d,]+)\s+\([^)]*\)\s+(\S.*)', line)
        if m: d[m.group(2)] = d.get(m.group(2), 0) + int(m.group(1).replace(',', ''))
    return d
a, b, n = load(sys.argv[1]), load(sys.argv[2]), int(sys.argv[3])
rows = sorted(((b.get(k, 0) - a.get(k, 0)) / n, k) for k in b)
for v, k in reversed(rows[-25:]):
    if v >= 1: print(f"{v:8.0f}  {k[:110]}")
PY
fi
rm -rf "$tmp"
