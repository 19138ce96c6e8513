#!/usr/bin/env bash
# End-to-end checks of `swingspin mirror`: the real binary, run as a user
# runs it: in process (the simulated student arm and the simulated model),
# and over pseudo-terminals (the student's BNO055 and the model's Maestro of
# two `swingspin sim` instances, through the real drivers). The figures are
# asserted in simulated time by tests/rig/mirror_test.cpp; here the command
# line, the JSON lines, the states and the exit statuses.
#
#   bash tests/apps/mirror_e2e.sh /path/to/swingspin /path/to/repo
#
# Prints one line per check, then "mirror_e2e: N passed, M failed". Exits 0
# when every check passed, 1 otherwise, 2 when called wrongly. Needs jq.
set -uo pipefail

prog=mirror_e2e
if (($# != 2)); then
  printf 'usage: bash %s /path/to/swingspin /path/to/repo\n' "$0" >&2
  exit 2
fi
bin=$1
repo=$2
if ! command -v jq > /dev/null; then
  printf '%s: jq is needed to read the JSON lines (apt-get install jq)\n' "$prog" >&2
  exit 1
fi
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done
  wait 2> /dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT

passed=0
failed=0
check() {
  local name=$1
  shift
  if "$@"; then
    passed=$((passed + 1))
    printf 'ok   %s\n' "$name"
  else
    failed=$((failed + 1))
    printf 'FAIL %s\n' "$name"
  fi
}
# wait_until SECONDS COMMAND...: until the command succeeds (a state, not a
# fixed wait: SECONDS only bounds a hang).
wait_until() {
  local secs=$1 i
  shift
  for ((i = 0; i < secs * 20; ++i)); do
    "$@" && return 0
    sleep 0.05
  done
  return 1
}

rig_maestro=$repo/rigs/gimbal_yxy_maestro.toml

# --- in process ------------------------------------------------------------------------
"$bin" mirror --rig "$rig_maestro" --duration 3 --json > "$tmp/in.jsonl" 2> "$tmp/in.err"
status=$?
check "in process: exit status 0 after --duration" test "$status" -eq 0
check "in process: every line is JSON of schema 2" \
  bash -c "jq -e '.schema == 2' '$tmp/in.jsonl' > /dev/null"
check "in process: the summary ends the run at the duration, with samples" \
  bash -c "tail -n 1 '$tmp/in.jsonl' | jq -e '.event == \"summary\" and .end == \"duration\" and .samples > 100' > /dev/null"
check "in process: the model follows, with both arms and the error reported" \
  bash -c "jq -s -e '[.[] | select(.event == \"mirror\" and .state == \"following\" and .student != null and .model.isb != null and (.error_deg | type) == \"number\")] | length > 5' '$tmp/in.jsonl' > /dev/null"
check "in process: circumduction is within the model's reach (never clamped)" \
  bash -c "jq -s -e '[.[] | select(.event == \"mirror\" and .clamped)] | length == 0' '$tmp/in.jsonl' > /dev/null"

"$bin" mirror --rate-hz 5 > /dev/null 2>&1
check "a rate out of range is a usage error (2)" test $? -eq 2
"$bin" mirror --rig "$tmp/none.toml" > /dev/null 2> "$tmp/norig.err"
check "a missing rig file fails (1), naming it" \
  bash -c "test $? -eq 1 && grep -q none.toml '$tmp/norig.err'"

# --- over pseudo-terminals: a student's BNO055, the model's Maestro ----------------------
"$bin" sim --rig "$rig_maestro" --link-dir "$tmp/student" --duration 600 --status 0 \
  > "$tmp/student.out" 2>&1 &
pids+=($!)
"$bin" sim --rig "$rig_maestro" --link-dir "$tmp/model" --duration 600 --status 0 \
  > "$tmp/model.out" 2>&1 &
pids+=($!)
if wait_until 60 test -e "$tmp/student/bno055" -a -e "$tmp/model/maestro"; then
  timeout 120 "$bin" mirror --rig "$rig_maestro" --port "$tmp/student/bno055" \
    --servo-port "$tmp/model/maestro" --duration 3 --json > "$tmp/pty.jsonl" 2> "$tmp/pty.err"
  status=$?
  check "over ptys: exit status 0 after --duration" test "$status" -eq 0
  check "over ptys: the student is the BNO055, the model the Maestro" \
    bash -c "grep -q BNO055 '$tmp/pty.err' && grep -qi maestro '$tmp/pty.err'"
  check "over ptys: samples arrive and the model follows them" \
    bash -c "tail -n 1 '$tmp/pty.jsonl' | jq -e '.event == \"summary\" and .samples > 50' > /dev/null && jq -s -e '[.[] | select(.event == \"mirror\" and .state == \"following\")] | length > 5' '$tmp/pty.jsonl' > /dev/null"
else
  check "the simulated devices made their links" false
fi

printf '%s: %d passed, %d failed\n' "$prog" "$passed" "$failed"
((failed == 0))
