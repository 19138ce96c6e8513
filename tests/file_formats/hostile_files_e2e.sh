#!/usr/bin/env bash
# The real binary given hostile files, as a user would give them: a rig or
# calibration file with a table header or dotted key of 32,000 parts (a
# 64 KB file, which overflowed the TOML parser's stack: exit 139), a 2 MiB
# rig file, /dev/zero. Each must end with a clear error (exit 1 or 2 and
# the reason on stderr), never a crash or a read without end.
#
#   bash tests/file_formats/hostile_files_e2e.sh /path/to/swingspin
#
# Prints one line per check, then "hostile_files_e2e: N passed, M failed";
# exits 0 when every check passed.
set -euo pipefail

prog=hostile_files_e2e
if (($# != 1)); then
  printf 'usage: bash %s /path/to/swingspin\n' "$0" >&2
  exit 2
fi
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

passed=0
failed=0

# check NAME EXPECTED_TEXT COMMAND...: the command fails cleanly (exit 1 or
# 2, within 60 s) and says EXPECTED_TEXT on stderr.
check() {
  local name=$1 expected=$2
  shift 2
  local status=0
  timeout 60 "$@" >"$tmp/out" 2>"$tmp/err" </dev/null || status=$?
  if [[ $status -ne 1 && $status -ne 2 ]]; then
    printf 'FAIL %s: exit %d (expected 1 or 2)\n' "$name" "$status"
    sed 's/^/    /' "$tmp/err" | head -5
    failed=$((failed + 1))
  elif ! grep -qF -- "$expected" "$tmp/err"; then
    printf 'FAIL %s: stderr does not say "%s":\n' "$name" "$expected"
    sed 's/^/    /' "$tmp/err" | head -5
    failed=$((failed + 1))
  else
    printf 'ok   %s\n' "$name"
    passed=$((passed + 1))
  fi
}

# A header of 32,000 parts after a valid start, and a dotted key.
{
  printf '[rig]\nname = "x"\nhumerus_length_m = 0.3\n['
  for ((i = 1; i < 32000; i++)); do printf 'a.'; done
  printf 'a]\n'
} >"$tmp/deep_header.toml"
{
  for ((i = 1; i < 32000; i++)); do printf 'k.'; done
  printf 'k = 1\n'
} >"$tmp/deep_key.toml"
# 2 MiB: a valid start and a long comment.
{
  printf '[rig]\nname = "x"\n#'
  head -c $((2 << 20)) /dev/zero | tr '\0' x
  printf '\n'
} >"$tmp/big.toml"

deep='table headers and dotted keys may have at most 8 parts'
check "drive --rig with a deep header" "$deep" "$bin" drive --rig "$tmp/deep_header.toml" --isb 0 0 0
check "drive --rig with a deep dotted key" "$deep" "$bin" drive --rig "$tmp/deep_key.toml" --isb 0 0 0
check "drive --rig with a 2 MiB file" "larger than 1048576 bytes" \
  "$bin" drive --rig "$tmp/big.toml" --isb 0 0 0
check "drive --rig /dev/zero" "larger than 1048576 bytes" "$bin" drive --rig /dev/zero --isb 0 0 0
check "readout --rig with a deep header" "$deep" \
  "$bin" readout --rig "$tmp/deep_header.toml" --pace 0 --duration 0.1
check "readout --calibration with a deep header" "$deep" \
  "$bin" readout --calibration "$tmp/deep_header.toml" --pace 0 --duration 0.1
check "readout --calibration with a deep dotted key" "$deep" \
  "$bin" readout --calibration "$tmp/deep_key.toml" --pace 0 --duration 0.1
check "readout --calibration /dev/zero" "larger than 1048576 bytes" \
  "$bin" readout --calibration /dev/zero --pace 0 --duration 0.1

printf '%s: %d passed, %d failed\n' "$prog" "$passed" "$failed"
((failed == 0))
