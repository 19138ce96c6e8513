#!/usr/bin/env bash
# The real binary given hostile files, as a user would give them: a rig or
# calibration file with a table header or dotted key of 32,000 parts (a
# 64 KB file, which overflowed the TOML parser's stack: exit 139), a 2 MiB
# rig file, /dev/zero; targets with hostile numbers (1e308, NaN, an
# elevation of 200 deg) on the command line, in sequences and in frames
# JSON; Ctrl-C during an hour's wait. Each must end with a clear error
# (exit 1 or 2 and the reason on stderr), never a crash, a move or a read
# without end.
#
#   bash tests/file_formats/hostile_files_e2e.sh /path/to/swingspin
#
# Prints one line per check, then "hostile_files_e2e: N passed, M failed";
# exits 0 when every check passed.
set -euo pipefail
# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

e2e_bin "$@"
e2e_begin hostile_files_e2e

# refused NAME EXPECTED_TEXT COMMAND...: the command fails cleanly (exit 1
# or 2, within 60 s) and says EXPECTED_TEXT on stderr.
refused() {
  local name=$1 expected=$2
  shift 2
  local status=0
  timeout 60 "$@" >"$tmp/out" 2>"$tmp/err" </dev/null || status=$?
  if [[ $status -ne 1 && $status -ne 2 ]]; then
    fail "$name: exit $status (expected 1 or 2)" "$tmp/err"
  elif ! grep -qF -- "$expected" "$tmp/err"; then
    fail "$name: stderr does not say \"$expected\":" "$tmp/err"
  else
    pass "$name"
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
refused "drive --rig with a deep header" "$deep" "$bin" drive --rig "$tmp/deep_header.toml" --isb 0 0 0
refused "drive --rig with a deep dotted key" "$deep" "$bin" drive --rig "$tmp/deep_key.toml" --isb 0 0 0
refused "drive --rig with a 2 MiB file" "larger than 1048576 bytes" \
  "$bin" drive --rig "$tmp/big.toml" --isb 0 0 0
refused "drive --rig /dev/zero" "larger than 1048576 bytes" "$bin" drive --rig /dev/zero --isb 0 0 0
refused "readout --rig with a deep header" "$deep" \
  "$bin" readout --rig "$tmp/deep_header.toml" --pace 0 --duration 0.1
refused "readout --calibration with a deep header" "$deep" \
  "$bin" readout --calibration "$tmp/deep_header.toml" --pace 0 --duration 0.1
refused "readout --calibration with a deep dotted key" "$deep" \
  "$bin" readout --calibration "$tmp/deep_key.toml" --pace 0 --duration 0.1
refused "readout --calibration /dev/zero" "larger than 1048576 bytes" \
  "$bin" readout --calibration /dev/zero --pace 0 --duration 0.1

# --- hostile numbers: one validation wherever a target enters ---------------------
# Each is refused before anything moves (no move event), naming the ISB
# angle and what is wrong with it.
nomove() {
  local name=$1 expected=$2
  shift 2
  refused "$name" "$expected" "$@"
  if grep -q '"event":"move"' "$tmp/out"; then
    fail "$name: it moved"
  fi
}
nomove "drive --isb 0 1e308 0" "ISB elevation 1e+308 deg is outside 0..180" \
  "$bin" drive --json --isb 0 1e308 0
nomove "drive --isb 1e308 0 0" "ISB plane of elevation 1e+308 deg is beyond a full turn" \
  "$bin" drive --json --isb 1e308 0 0
nomove "drive --isb 0 0 -1e308" "ISB axial rotation -1e+308 deg is beyond a full turn" \
  "$bin" drive --json --isb 0 0 -1e308
nomove "drive --axis-angle 1 0 0 1e308" "--axis-angle: the angle 1e+308 deg is beyond a full turn" \
  "$bin" drive --json --axis-angle 1 0 0 1e308
nomove "drive --isb nan 0 0" "ISB plane of elevation nan deg is not a finite number" \
  "$bin" drive --json --isb nan 0 0
nomove "drive --isb 0 200 0" "ISB elevation 200 deg is outside 0..180" \
  "$bin" drive --json --isb 0 200 0
printf 'isb 30 45 0\nisb 1e308 45 0\n' >"$tmp/far.seq"
nomove "a sequence's isb 1e308 45 0" "far.seq:2: ISB plane of elevation 1e+308 deg is beyond" \
  "$bin" drive --json --sequence "$tmp/far.seq"
printf 'isb 30 45 0\nwait 1e308\n' >"$tmp/long_wait.seq"
nomove "a sequence's wait 1e308" "long_wait.seq:2: wait \"1e308\" is longer than the longest wait" \
  "$bin" drive --json --sequence "$tmp/long_wait.seq"
# frames answers on stdout, one error object for the line.
status=0
printf '{"rotation": {"axis": [0,0,1], "angle_deg": 1e308}, "axis": [0,1,0]}\n' |
  timeout 60 "$bin" frames decompose >"$tmp/out" 2>"$tmp/err" || status=$?
if [[ $status -eq 1 ]] &&
  [[ $(jq -r '.error.code + " " + .error.message' "$tmp/out") == "out_of_range rotation.angle_deg: the angle 1e+308 deg is beyond 1e+09 deg"* ]]; then
  pass "frames decompose with angle_deg 1e308"
else
  fail "frames decompose with angle_deg 1e308: exit $status, $(cat "$tmp/out")"
fi

# --- Ctrl-C during a wait ---------------------------------------------------------
# A wait of an hour on the wall clock (--realtime): Ctrl-C once the first
# move is reported ends it within a tick. Synchronised on the move event;
# the 60 s timeout only guards against a wait that ignores the signal.
printf 'isb 0 30 0\nwait 3600\nisb 0 60 0\n' >"$tmp/wait.seq"
"$bin" drive --realtime --json --sequence "$tmp/wait.seq" >"$tmp/wait.out" 2>"$tmp/wait.err" &
drive_pid=$!
for ((i = 0; i < 600; i++)); do
  grep -q '"event":"move"' "$tmp/wait.out" 2>/dev/null && break
  sleep 0.1
done
kill -INT "$drive_pid" 2>/dev/null || true
status=0
timeout 60 tail --pid="$drive_pid" -f /dev/null || status=$?
if ((status != 0)); then
  kill -KILL "$drive_pid" 2>/dev/null || true
  fail "Ctrl-C during a 3600 s wait: still waiting after 60 s"
else
  wait "$drive_pid" && code=0 || code=$?
  moves=$(grep -c '"event":"move"' "$tmp/wait.out" || true)
  if ((moves == 1)) && ((code != 0)) && grep -q 'stopped by Ctrl-C' "$tmp/wait.err"; then
    pass "Ctrl-C during a 3600 s wait ends it (exit $code, 1 move of 2)"
  else
    fail "Ctrl-C during a 3600 s wait: exit $code after $moves moves" "$tmp/wait.err"
  fi
fi

e2e_end
