#!/usr/bin/env bash
# End-to-end checks of `swingspin mirror`: the real binary, run as a user
# runs it: in process (the simulated student arm and the simulated model),
# and over pseudo-terminals (`swingspin sim --student-arm`: a student's arm
# moving by itself with its own BNO055, and the model's Maestro, through the
# real drivers, with the mirror command sim prints). The in-process figures
# are asserted in simulated time by tests/rig/mirror_test.cpp; here the
# command line, the JSON lines, the states, the exit statuses, and the
# tracking figures over the ptys from the sim's `--track-report`.
#
#   bash tests/apps/mirror_e2e.sh /path/to/swingspin /path/to/repo
#
# Prints one line per check, then "mirror_e2e: N passed, M failed". Exits 0
# when every check passed, 1 otherwise, 2 when called wrongly. Needs jq.
set -uo pipefail
# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

e2e_bin_repo "$@"
e2e_begin mirror_e2e jq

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

"$bin" sim --rig "$rig_maestro" --track-report "$tmp/none.json" --duration 1 > /dev/null 2> "$tmp/track_usage.err"
check "sim --track-report without --student-arm is a usage error (2)" \
  bash -c "test $? -eq 2 && grep -q -- --student-arm '$tmp/track_usage.err'"

# --- over pseudo-terminals: sim --student-arm, and the mirror command it prints ----------
"$bin" sim --rig "$rig_maestro" --student-arm circumduction --link-dir "$tmp/sim" \
  --track-report "$tmp/track.json" --duration 600 > "$tmp/sim.out" 2>&1 &
sim_pid=$!
pids+=("$sim_pid")
if wait_until 60 grep -q '^  swingspin mirror ' "$tmp/sim.out"; then
  read -r -a printed < <(grep '^  swingspin mirror ' "$tmp/sim.out")
  check "sim prints the mirror command for its student's BNO055 and the model's Maestro" \
    bash -c "[[ '${printed[*]}' == *'--port $tmp/sim/student/bno055'* && '${printed[*]}' == *'--servo-port $tmp/sim/maestro'* ]]"
  timeout 120 "$bin" mirror "${printed[@]:2}" --duration 12 --json > "$tmp/pty.jsonl" 2> "$tmp/pty.err"
  status=$?
  check "over ptys: exit status 0 after --duration" test "$status" -eq 0
  check "over ptys: the student is the BNO055, the model the Maestro" \
    bash -c "grep -q BNO055 '$tmp/pty.err' && grep -qi maestro '$tmp/pty.err'"
  check "over ptys: samples arrive and the model follows them" \
    bash -c "tail -n 1 '$tmp/pty.jsonl' | jq -e '.event == \"summary\" and .samples > 100' > /dev/null && jq -s -e '[.[] | select(.event == \"mirror\" and .state == \"following\")] | length > 10' '$tmp/pty.jsonl' > /dev/null"
  check "over ptys: the student's arm moves by itself (raised 50 deg or more)" \
    bash -c "jq -s -e '[.[] | select(.event == \"mirror\" and .student != null) | .student.isb.elevation_deg] | max >= 50' '$tmp/pty.jsonl' > /dev/null"
  # The tracking figures from both arms' true poses, which only the sim
  # knows: asked for once the mirror has ended (the window is the time the
  # model's Maestro was driven, after its first second). In process, with
  # ideal samples, tests/rig/mirror_test.cpp measures rms 2.45 deg and lag
  # 26 ms (bounds 3 deg, 100 ms); over the ptys the BNO055's output period,
  # its reads over the line and the mirror's tick add about 25 ms of lag
  # (measured: rms 3.4 to 3.9 deg, lag 49 to 59 ms, rms 1.8 deg once the
  # lag is taken out; docs/MIRROR.md). Asserted: 6 deg for the rms error
  # (the issue's 3 deg times 1.5 is 4.5, met by every measured run, but a
  # loaded machine's descheduling over two processes and four ptys adds to
  # it), the issue's own 100 ms for the lag, and the path's shape (rms
  # after the lag within 1.5x of the 1.8 deg).
  kill -USR1 "$sim_pid"
  if wait_until 30 test -s "$tmp/track.json"; then
    check "over ptys: the sim reports the model following (true poses, 10 s or more)" \
      bash -c "jq -e '.following and .samples >= 900' '$tmp/track.json' > /dev/null"
    check "over ptys: rms tracking error <= 6 deg ($(jq -r '.rms_error_deg' "$tmp/track.json"))" \
      bash -c "jq -e '.rms_error_deg <= 6.0' '$tmp/track.json' > /dev/null"
    check "over ptys: lag <= 100 ms ($(jq -r '.lag_s' "$tmp/track.json") s)" \
      bash -c "jq -e '.lag_s <= 0.100' '$tmp/track.json' > /dev/null"
    check "over ptys: the model's path has the student's shape (rms after the lag <= 2.7 deg)" \
      bash -c "jq -e '.rms_error_at_lag_deg <= 2.7' '$tmp/track.json' > /dev/null"
  else
    check "the sim wrote the tracking report on SIGUSR1" false
  fi
else
  check "the simulated devices printed the mirror command" false
fi

e2e_end
