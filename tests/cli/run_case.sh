#!/usr/bin/env bash
# One bad-input case of tests/cli/bad_input.table, run through the `rapr` binary from the inputs
# folder (relative paths in the table are relative to it). Passes when rapr exits with the expected
# code, within the time limit (never a hang: `timeout`), without a signal (never a crash), and its
# stderr matches the expected pattern (the message names the file, key and line).
# @SRC@ is the source tree's root.
# Usage: run_case.sh RAPR INPUTS_DIR EXPECTED_EXIT STDERR_REGEX|- STDIN_FILE|- ARG...
#   ARG may contain @OUT@ (a fresh temporary folder), @COPY:DIR@ (inputs/DIR copied into it) and
#   @GEN:KIND@ (a generated file, below).
set -u
RAPR=$1 INPUTS=$2 WANT=$3 REGEX=$4 STDIN=$5
shift 5
INPUTS=$(cd "$INPUTS" && pwd) || exit 1
SRC=$(cd "$INPUTS/../../.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# Run in a scratch folder holding links to the inputs (MuJoCo writes MUJOCO_LOG.TXT to the cwd).
mkdir "$out/cwd" && ln -s "$INPUTS"/* "$out/cwd/" && cd "$out/cwd" || exit 1
gen() {  # KIND -> path of a generated input
  case $1 in
    deep_yaml) f=$out/deep.yaml; { printf 'name: deep\nphases: '; head -c 200000 /dev/zero | tr '\0' '['; } > "$f" ;;
    deep_json) f=$out/deep.json; { printf '{"pose": '; head -c 200000 /dev/zero | tr '\0' '['; } > "$f" ;;
    big_yaml) f=$out/big.yaml; { printf 'name: big\nphases:\n'; for _ in $(seq 1 20000); do printf '  - {name: p, mode: collaborative, duration_s: 0.0001}\n'; done; printf 'bogus_key: 1\n'; } > "$f" ;;
    big_json) f=$out/big.json; { printf '{"pose": {"position_m": [0, 0, 0.52], "quaternion_wxyz": [1, 0, 0, 0]}, "twist": ['; for _ in $(seq 1 200000); do printf '0, '; done; printf '0]}'; } > "$f" ;;
    binary) f=$out/binary.yaml; head -c 65536 /dev/urandom > "$f" ;;
    empty) f=$out/empty; : > "$f" ;;
    *) echo "run_case: unknown generator $1" >&2; exit 1 ;;
  esac
  echo "$f"
}
args=()
for a in "$@"; do
  a=${a//@OUT@/$out}
  a=${a//@SRC@/$SRC}
  while [[ $a =~ @COPY:([a-z_]+)@ ]]; do  # a committed run folder, copied (commands write there)
    cp -rL "${BASH_REMATCH[1]}" "$out/" 2>/dev/null || mkdir -p "$out/${BASH_REMATCH[1]}"
    a=${a/${BASH_REMATCH[0]}/$out/${BASH_REMATCH[1]}}
  done
  while [[ $a =~ @GEN:([a-z_]+)@ ]]; do a=${a/${BASH_REMATCH[0]}/$(gen "${BASH_REMATCH[1]}")}; done
  args+=("$a")
done
if [[ $STDIN == - ]]; then STDIN=/dev/null; fi
timeout -k 5 120 "$RAPR" "${args[@]}" < "$STDIN" > "$out/stdout" 2> "$out/stderr"
rc=$?
echo "rapr ${args[*]} -> exit $rc"
sed -n '1,12p' "$out/stderr"
if (( rc == 124 || rc == 137 )); then echo "FAIL: hang (killed by the 120 s timeout)"; exit 1; fi
if (( rc > 128 )); then echo "FAIL: crash (signal $((rc - 128)))"; exit 1; fi
if [[ $rc != "$WANT" ]]; then echo "FAIL: exit $rc, expected $WANT"; exit 1; fi
if [[ $REGEX != - ]] && ! grep -Eq -- "$REGEX" "$out/stderr"; then echo "FAIL: stderr does not match /$REGEX/"; exit 1; fi
echo "ok"
