#!/usr/bin/env bash
# End-to-end checks of a lesson as a teacher runs it (`drive`, `demo`, their
# --check) with the real binary, on the in-process simulated rig and on
# `swingspin sim`'s Dynamixel bus on a pseudo-terminal:
#  - a sequence whose line 4 is unreachable moves nothing, and says why in
#    ISB degrees and rig-file keys;
#  - --check runs for every shipped rig with every shipped sequence and the
#    demo, and moves nothing (the pose over a port is unchanged after it);
#  - a move with a large joint travel for a small turn is announced before
#    it starts;
#  - --json errors (drive and demo) are an object on stdout; --sequence -
#    reads stdin;
#  - the demo run twice in a row over a port gives the same conclusion;
#  - a lost link is reported in plain words, with where and how to go on;
#  - drive --resume after Ctrl-C starts from the measured pose and goes on.
#
#   bash tests/apps/lesson_e2e.sh /path/to/swingspin /path/to/repo
#
# Prints one line per check (ok / FAIL), then "lesson_e2e: N passed, M
# failed"; exits 0 when every check passed. Needs jq. Synchronises on
# files and exit statuses, never on a fixed sleep (the polls have deadlines
# for failures only).
set -uo pipefail
# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

e2e_bin_repo "$@"
e2e_begin lesson_e2e jq
sim_pid=
e2e_cleanup() {
  if [[ -n $sim_pid ]]; then
    kill -INT "$sim_pid" 2> /dev/null
    wait "$sim_pid" 2> /dev/null
  fi
}

# --- a lesson is checked whole ---------------------------------------------------
printf 'isb 0 30 0\nisb 0 60 0\nisb 90 90 0\nisb 90 90 170\n' > "$tmp/far.seq"
status=0
timeout 120 "$bin" drive --json --sequence "$tmp/far.seq" > "$tmp/out" 2> "$tmp/err" || status=$?
moves=$(grep -c '"event":"move"' "$tmp/out")
msg=$(jq -r 'select(.event == "error") | .message' "$tmp/out")
if ((status == 1 && moves == 0)) && [[ $msg == *"far.seq:4"* && $msg == *"nothing has moved"* ]]; then
  pass "a sequence whose line 4 is unreachable moves nothing (exit $status, $moves moves)"
else
  fail "a sequence whose line 4 is unreachable moves nothing (exit $status, $moves moves)" "$tmp/err"
fi
# In words a teacher can act on: ISB degrees, the rig-file key, the nearest pose.
if grep -q 'the target: plane 90.0, elevation 90.0, axial 170.0 deg (ISB)' "$tmp/err" &&
  grep -q 'max_deg of the \[\[joint\]\] named "axial_rotation" from 100.0 to 170.0' "$tmp/err" &&
  grep -q 'nearest pose this rig can reach: plane 90.0, elevation 90.0, axial 100.0 deg (ISB)' "$tmp/err"; then
  pass "the refusal names the target in ISB degrees, the limit to widen and the nearest pose"
else
  fail "the refusal names the target in ISB degrees, the limit to widen and the nearest pose" "$tmp/err"
fi
status=0
timeout 120 "$bin" drive --check --sequence "$tmp/far.seq" > "$tmp/out" 2> "$tmp/err" || status=$?
if ((status == 1)) && grep -q 'far.seq:4' "$tmp/err" && ! grep -q 'would run' "$tmp/out"; then
  pass "drive --check refuses the same sequence (exit $status)"
else
  fail "drive --check refuses the same sequence (exit $status)" "$tmp/err"
fi

# --- --check for every shipped rig with every shipped sequence and the demo --------
pairs=0
bad=0
for rig in "$repo"/rigs/*.toml; do
  for seq in "$repo"/sequences/*.seq; do
    pairs=$((pairs + 1))
    n=$(grep -cE '^[[:space:]]*(home|isb|quaternion|axis_angle|rotate|swing|point|spin|frame)\b' "$seq")
    status=0
    timeout 300 "$bin" drive --check --json --rig "$rig" --sequence "$seq" > "$tmp/out" 2> "$tmp/err" ||
      status=$?
    checks=$(grep -c '"event":"check"' "$tmp/out")
    would=$(jq -r 'select(.event == "check_summary") | .would_run' "$tmp/out")
    if ((status != 0 || checks != n)) || [[ $would != true ]]; then
      bad=$((bad + 1))
      printf '    %s with %s: exit %d, %d of %d moves checked\n' "${rig##*/}" "${seq##*/}" \
        "$status" "$checks" "$n"
      head -3 "$tmp/err" | sed 's/^/      /'
    fi
  done
  pairs=$((pairs + 1))
  status=0
  timeout 300 "$bin" demo --check --json --rig "$rig" > "$tmp/out" 2> "$tmp/err" || status=$?
  if ((status != 0)) || [[ $(jq -r 'select(.event == "check_summary") | .would_run' "$tmp/out") != true ]]; then
    bad=$((bad + 1))
    printf '    %s with the demo: exit %d\n' "${rig##*/}" "$status"
    head -3 "$tmp/err" | sed 's/^/      /'
  fi
done
if ((bad == 0 && pairs > 0)); then
  pass "--check: all $pairs (rig, sequence or demo) pairs would run"
else
  fail "--check: $bad of $pairs (rig, sequence or demo) pairs would not run"
fi

# --- a large joint travel for a small turn is announced -------------------------------
status=0
timeout 60 "$bin" drive --check --json --axis-angle 0 0 1 1.5708 > "$tmp/out" 2> "$tmp/err" || status=$?
if ((status == 0)) && jq -s -e 'map(select(.event == "check")) | length == 1 and (.[0] | .large_joint_travel == true and (.joint_travel_deg | max) > 45 and .turn_deg < 2)' "$tmp/out" > /dev/null; then
  pass "drive --check shows the large joint travel of a 1.6 deg turn from hanging"
else
  fail "drive --check shows the large joint travel of a 1.6 deg turn from hanging" "$tmp/out"
fi
status=0
timeout 60 "$bin" drive --json --axis-angle 0 0 1 1.5708 > "$tmp/out" 2> "$tmp/err" || status=$?
order=$(jq -r '.event' "$tmp/out" | tr '\n' ' ')
if ((status == 0)) && [[ $order == "caution move summary "* ]]; then
  pass "drive announces the large joint travel before the move ($order)"
else
  fail "drive announces the large joint travel before the move (exit $status: $order)" "$tmp/err"
fi
timeout 60 "$bin" drive --isb 0 90 0 > "$tmp/out" 2> "$tmp/err"
if ! grep -q CAUTION "$tmp/out"; then
  pass "a plain 90 deg abduction is not announced"
else
  fail "a plain 90 deg abduction is not announced" "$tmp/out"
fi

# --- scripting: errors as JSON on stdout; a sequence on stdin ------------------------
status=0
timeout 60 "$bin" drive --json --isb 0 200 0 > "$tmp/out" 2> "$tmp/err" || status=$?
if ((status == 2)) && jq -s -e 'map(select(.event == "error")) | length == 1 and (.[0] | .code == "out_of_range" and .exit_status == 2 and (.message | test("elevation 200 deg is outside 0..180")))' "$tmp/out" > /dev/null &&
  grep -q 'elevation 200 deg is outside' "$tmp/err"; then
  pass "drive --json reports a bad target as an error object on stdout and text on stderr"
else
  fail "drive --json reports a bad target as an error object on stdout (exit $status)" "$tmp/out"
fi
status=0
printf 'label up\nisb 0 90 0\nwait 0.1\nhome\n' |
  timeout 60 "$bin" drive --json --sequence - > "$tmp/out" 2> "$tmp/err" || status=$?
if ((status == 0)) && [[ $(grep -c '"event":"move"' "$tmp/out") == 2 ]] &&
  near "$(jq -r 'select(.event == "move" and .label == "up") | .reached.isb.elevation_deg' "$tmp/out")" 90 1.5; then
  pass "drive --sequence - runs a sequence from standard input"
else
  fail "drive --sequence - runs a sequence from standard input (exit $status)" "$tmp/err"
fi
status=0
printf 'isb 0 90 0\nisb 0 400 0\n' |
  timeout 60 "$bin" drive --json --sequence - > "$tmp/out" 2> "$tmp/err" || status=$?
if ((status == 1)) && grep -q '<stdin>:2' "$tmp/err" && ! grep -q '"event":"move"' "$tmp/out"; then
  pass "a bad line on standard input names <stdin>:2 and moves nothing"
else
  fail "a bad line on standard input names <stdin>:2 and moves nothing (exit $status)" "$tmp/err"
fi

# demo --json as well: an error object on stdout, the text on stderr.
status=0
timeout 60 "$bin" demo --json --rig "$tmp/no-such-rig.toml" > "$tmp/out" 2> "$tmp/err" || status=$?
if ((status == 1)) && jq -s -e 'length == 1 and (.[0] | .event == "error" and .code == "not_found" and .exit_status == 1 and (.message | test("no-such-rig.toml")))' "$tmp/out" > /dev/null &&
  grep -q 'swingspin demo: rig file not found' "$tmp/err"; then
  pass "demo --json reports a missing rig file as an error object on stdout and text on stderr"
else
  fail "demo --json reports a missing rig file as an error object (exit $status)" "$tmp/out"
fi
timeout 120 "$bin" demo --json --realtime > "$tmp/demo_stop.out" 2> "$tmp/demo_stop.err" &
demo_pid=$!
wait_until 120 grep -q '"event":"step"' "$tmp/demo_stop.out"
kill -INT "$demo_pid" 2> /dev/null
wait "$demo_pid" && status=0 || status=$?
if ((status == 1)) && jq -s -e 'map(select(.event == "error")) | length == 1 and (.[0] | (.message | test("Ctrl-C")) and .exit_status == 1)' "$tmp/demo_stop.out" > /dev/null &&
  grep -q 'Ctrl-C' "$tmp/demo_stop.err"; then
  pass "demo --json stopped by Ctrl-C ends with an error object naming it"
else
  fail "demo --json stopped by Ctrl-C ends with an error object (exit $status)" "$tmp/demo_stop.out"
fi

# --- over a port: --check moves nothing; the demo twice gives one conclusion ----------
rig_dxl=$repo/rigs/gimbal_yxy_dynamixel.toml
links=$tmp/sim
"$bin" sim --rig "$rig_dxl" --link-dir "$links" --duration 600 > "$tmp/sim.out" 2>&1 &
sim_pid=$!
if wait_until 60 test -e "$links/dynamixel"; then
  port=$links/dynamixel
  timeout 120 "$bin" drive --check --rig "$rig_dxl" --port "$port" --isb 0 90 0 > "$tmp/c1" 2>&1
  s1=$?
  timeout 120 "$bin" drive --check --json --rig "$rig_dxl" --port "$port" --isb 0 90 0 > "$tmp/c2" 2>&1
  s2=$?
  elev=$(jq -r 'select(.event == "check_summary") | .start.isb.elevation_deg' "$tmp/c2" 2> /dev/null)
  if ((s1 == 0 && s2 == 0)) && near "$elev" 0 0.5; then
    pass "drive --check over a port moves nothing (the arm still hangs: elevation $elev deg)"
  else
    fail "drive --check over a port moves nothing (exit $s1 $s2, elevation $elev)" "$tmp/c2"
  fi
  for run in 1 2; do
    timeout 300 "$bin" demo --json --rig "$rig_dxl" --port "$port" > "$tmp/demo$run" 2> "$tmp/demo$run.err"
    eval "d$run=$?"
  done
  # Independent of the demo's own text: the paradox is a 90 deg spin about
  # the long axis, with the long axis back where it started (hanging).
  a1=$(jq -r 'select(.event == "paradox") | .axial_rotation_deg' "$tmp/demo1")
  a2=$(jq -r 'select(.event == "paradox") | .axial_rotation_deg' "$tmp/demo2")
  l2=$(jq -r 'select(.event == "paradox") | .long_axis_from_start_deg' "$tmp/demo2")
  first=$(jq -r 'select(.event == "start") | .moves_to_hanging_first' "$tmp/demo2")
  if ((d1 == 0 && d2 == 0)) && near "${a1:-0}" -90 2 && near "${a2:-0}" -90 2 && near "${l2:-9}" 0 1 &&
    [[ $first == true ]]; then
    pass "the demo twice over a port: both turn $a1 / $a2 deg about the long axis; the second moves to hanging first"
  else
    fail "the demo twice over a port (exit $d1 $d2; axial $a1 / $a2; long axis $l2; hanging first: $first)" "$tmp/demo2.err"
  fi
  kill -INT "$sim_pid" 2> /dev/null
  wait "$sim_pid" 2> /dev/null
  sim_pid=
else
  fail "swingspin sim did not make its links" "$tmp/sim.out"
fi

# --- a lost link, in plain words --------------------------------------------------
# The device goes away (swingspin sim ends) during the wait after the first
# move: drive says it lost the link, where, that the arm holds, and how to
# go on. Synchronised on the move event; the timeout guards a hang only.
links=$tmp/sim_lost
"$bin" sim --rig "$rig_dxl" --link-dir "$links" --duration 600 > "$tmp/sim_lost.out" 2>&1 &
sim_pid=$!
if wait_until 60 test -e "$links/dynamixel"; then
  printf 'isb 0 30 0\nwait 3600\nisb 0 60 0\n' > "$tmp/lost.seq"
  timeout 120 "$bin" drive --json --rig "$rig_dxl" --port "$links/dynamixel" --sequence "$tmp/lost.seq" \
    > "$tmp/lost.out" 2> "$tmp/lost.err" &
  drive_pid=$!
  wait_until 120 grep -q '"event":"move"' "$tmp/lost.out"
  kill -INT "$sim_pid" 2> /dev/null
  wait "$sim_pid" 2> /dev/null
  sim_pid=
  wait "$drive_pid" && code=0 || code=$?
  if ((code == 1)) && grep -q 'during the wait before line 3: isb 0 60 0: lost the link to the Dynamixel bus on' "$tmp/lost.err" &&
    grep -q 'the arm holds where it was. To go on, check its cable, port and power' "$tmp/lost.err" &&
    jq -s -e 'map(select(.event == "error")) | length == 1' "$tmp/lost.out" > /dev/null; then
    pass "a lost link during a wait is reported in plain words, with where and how to go on"
  else
    fail "a lost link during a wait is reported in plain words (exit $code)" "$tmp/lost.err"
  fi
else
  fail "swingspin sim did not make its links" "$tmp/sim_lost.out"
fi

# --- drive --resume: a new run after Ctrl-C goes on from where the arm stands -------
status=0
timeout 60 "$bin" drive --resume --json --isb 0 45 0 > "$tmp/out" 2> "$tmp/err" || status=$?
if ((status == 0)) && [[ $(jq -r '.event' "$tmp/out" | head -1) == resume ]] &&
  jq -s -e 'map(select(.event == "resume")) | length == 1 and (.[0] | .acknowledged == null)' "$tmp/out" > /dev/null &&
  near "$(jq -r 'select(.event == "resume") | .start.isb.elevation_deg' "$tmp/out")" 0 0.5; then
  pass "drive --resume in process: a resume event first, nothing latched, measured from hanging"
else
  fail "drive --resume in process (exit $status)" "$tmp/out"
fi
links=$tmp/sim_resume
"$bin" sim --rig "$rig_dxl" --link-dir "$links" --duration 600 > "$tmp/sim_resume.out" 2>&1 &
sim_pid=$!
if wait_until 60 test -e "$links/dynamixel"; then
  printf 'isb 0 30 0\nwait 3600\nisb 0 60 0\n' > "$tmp/resume.seq"
  timeout 120 "$bin" drive --json --rig "$rig_dxl" --port "$links/dynamixel" --sequence "$tmp/resume.seq" \
    > "$tmp/stop.out" 2> "$tmp/stop.err" &
  drive_pid=$!
  wait_until 120 grep -q '"event":"move"' "$tmp/stop.out"
  kill -INT "$drive_pid" 2> /dev/null
  wait "$drive_pid" && c1=0 || c1=$?
  c2=0
  timeout 120 "$bin" drive --resume --json --rig "$rig_dxl" --port "$links/dynamixel" --isb 0 60 0 \
    > "$tmp/resume.out" 2> "$tmp/resume.err" || c2=$?
  e0=$(jq -r 'select(.event == "resume") | .start.isb.elevation_deg' "$tmp/resume.out")
  e1=$(jq -r 'select(.event == "move") | .reached.isb.elevation_deg' "$tmp/resume.out")
  if ((c1 == 1 && c2 == 0)) && grep -q 'Ctrl-C' "$tmp/stop.err" && near "${e0:-0}" 30 1 &&
    near "${e1:-0}" 60 1.5; then
    pass "after Ctrl-C, drive --resume over a port starts from the measured $e0 deg and reaches $e1 deg"
  else
    fail "drive --resume over a port (exit $c1 $c2; start $e0, reached $e1)" "$tmp/resume.err"
  fi
  kill -INT "$sim_pid" 2> /dev/null
  wait "$sim_pid" 2> /dev/null
  sim_pid=
else
  fail "swingspin sim did not make its links" "$tmp/sim_resume.out"
fi

e2e_end
