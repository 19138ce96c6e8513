#!/usr/bin/env bash
# End to end: `demo`, `sim` and the option checks of `drive`, `mirror`,
# `demo` and `sim` with --mqtt, through a real mosquitto (passwords, an
# ACL), read by Debian's mosquitto_sub as the independent client:
#  - a bad --mqtt URL or an unreadable --mqtt-ca fails with exit 2 naming
#    the option, before any device is opened (the missing serial port given
#    beside it is never tried);
#  - demo publishes the model's pose as the readout's samples (schema 2,
#    unit quaternions, the sample's keys), a move and a reached event for
#    each move, the last pose reached equal to demo --json's own report;
#  - sim publishes the true poses of the model and the student's arm; the
#    model's follows `drive --port` over the simulated servo wire to the
#    commanded elevation;
#  - the broker killed (kill -9) and restarted on the same port mid-run: the
#    station reconnects by itself, its new retained status says so and
#    counts the samples it dropped meanwhile, and the samples come again.
#
#   bash tests/mqtt/mqtt_commands_e2e.sh /path/to/swingspin /path/to/repo
#
# Synchronised on the messages seen and on the processes' own output,
# never on sleeps; every wait has a 60 s hang guard.
set -uo pipefail
# shellcheck source=tests/mqtt/e2e_lib.sh
source "$(dirname "$0")/e2e_lib.sh"
# jq -e for a check: its output would hide the check's own line.
jq_quiet() { jq "$@" > /dev/null; }
e2e_bin_repo "$@"
e2e_start mqtt_commands_e2e
add_user lab labpw 'topic readwrite swingspin/lab/#'
add_user viewer viewpw 'topic read swingspin/#'
start_broker
cred=(--mqtt-credentials "$tmp/lab.cred")

# --- the options, checked before anything is opened ------------------------
no_port=$tmp/no-such-port
refused_first() { # NAME COMMAND...: exit 2, the --mqtt option named, the port never tried
  local name=$1
  shift
  "$@" > "$tmp/$name.out" 2> "$tmp/$name.err"
  local status=$?
  check "$name: exit 2" test "$status" -eq 2
  check "$name: the error names the option" grep -q -- '--mqtt' "$tmp/$name.err"
  check "$name: no device was opened first" bash -c "! grep -q 'no-such-port' '$tmp/$name.err'"
}
refused_first drive_bad_url "$bin" drive --port "$no_port" --isb 0 30 0 --mqtt bogus://x --station lab
refused_first drive_bad_ca "$bin" drive --port "$no_port" --isb 0 30 0 --mqtt mqtts://127.0.0.1:1 \
  --station lab --mqtt-ca "$tmp/no-such-ca.pem"
check "drive_bad_ca: the error names the CA file" grep -q -- '--mqtt-ca .*no-such-ca.pem' "$tmp/drive_bad_ca.err"
refused_first drive_no_station "$bin" drive --port "$no_port" --isb 0 30 0 --mqtt "$url"
refused_first mirror_bad_url "$bin" mirror --port "$no_port" --servo-port "$no_port" --mqtt bogus://x --station lab
refused_first demo_bad_url "$bin" demo --port "$no_port" --mqtt bogus://x --station lab
refused_first sim_bad_url "$bin" sim --link-dir "$tmp/no-sim" --mqtt bogus://x --station lab
check "sim_bad_url: no device link was made" test ! -e "$tmp/no-sim"

# --- demo ----------------------------------------------------------------------
subscribe demo viewer 'swingspin/lab/#'
"$bin" demo --json --mqtt "$url" --station lab "${cred[@]}" > "$tmp/demo.jsonl" 2> "$tmp/demo.err"
status=$?
check "demo --mqtt exits 0" test "$status" -eq 0
offline() { messages "$1" swingspin/lab/status | tail -n 1 | jq -e '.state == "offline"' > /dev/null 2>&1; }
check "the demo's station says offline at its end" until_true offline demo
messages demo swingspin/lab/sample > "$tmp/demo_samples.jsonl"
messages demo swingspin/lab/event > "$tmp/demo_events.jsonl"
published=$(sed -n 's/.*station lab: \([0-9]*\) samples published.*/\1/p' "$tmp/demo.err")
all_samples() { (($(messages demo swingspin/lab/sample | wc -l) == published)); }
check "every sample published arrived ($published)" until_true all_samples
check "the samples are the readout's (schema 2, unit quaternions, a UTC time)" \
  jq_quiet -s -e 'length > 10 and all(.[]; .schema == 2 and (.utc | test("Z$")) and
            has("isb") and has("swing_spin") and has("t_s") and
            ((.q_thorax_humerus | map(. * .) | add) - 1 | fabs) < 1e-9)' "$tmp/demo_samples.jsonl"
# readout --json's keys, from the simulated sensor: a demo sample has no
# other (but "utc"), and none of the sensor's own (the rig has no sensor).
"$bin" readout --json --duration 0.2 > "$tmp/readout.jsonl" 2> /dev/null
check "a demo sample's keys are a readout --json sample's (and utc)" \
  jq_quiet -e -n --slurpfile d "$tmp/demo_samples.jsonl" --slurpfile r "$tmp/readout.jsonl" \
  '(($d[0] | keys) - ($r[0] | keys) == ["utc"]) and ($d[0] | has("q_world_imu") | not)'
moves=$(jq -s '[.[] | select(.event == "step" or .event == "direct")] | length' "$tmp/demo.jsonl")
# Each move of the sequence, the way back (no line of its own) and the direct move.
check "a move and a reached event for each of the demo's $((moves + 1)) moves" \
  jq_quiet -s -e --argjson n $((moves + 1)) \
  '([.[] | select(.event == "move")] | length) == $n and ([.[] | select(.event == "reached")] | length) == $n' \
  "$tmp/demo_events.jsonl"
acked=$(sed -n 's/.*station lab: .* \([0-9]*\) events acknowledged.*/\1/p' "$tmp/demo.err")
check "every event arrived, as many as the broker acknowledged ($acked)" \
  test "$(wc -l < "$tmp/demo_events.jsonl")" -eq "$acked"
direct_q=$(jq -c 'select(.event == "direct") | .reached.q_thorax_humerus' "$tmp/demo.jsonl")
check "the last pose reached is demo --json's direct move ($direct_q)" \
  jq_quiet -s -e --argjson q "$direct_q" \
  '[.[] | select(.event == "reached")] | last | .q_thorax_humerus as $p |
   [range(4) | ($p[.] - $q[.]) | fabs] | max < 1e-9' "$tmp/demo_events.jsonl"
check "the demo's status said what it is" \
  bash -c "messages() { grep \"^\$2 \" \"$tmp/\$1.out\" | cut -d' ' -f2-; }; messages demo swingspin/lab/status | head -n 1 |
           jq -e '.state == \"online\" and .command == \"demo\" and .connects == 1' > /dev/null"

# --- sim, with the broker restarted mid-run ------------------------------------
subscribe sim viewer 'swingspin/lab/#'
rig=$repo/rigs/gimbal_yxy_maestro.toml
"$bin" sim --rig "$rig" --link-dir "$tmp/sim" --student-arm flexion --status 0.1 \
  --mqtt "$url" --station lab "${cred[@]}" > "$tmp/sim.out" 2> "$tmp/sim.err" &
sim_pid=$!
pids+=("$sim_pid")
sim_samples() { messages sim swingspin/lab/sample; }
student_sample() {
  sim_samples | tail -n 1 | jq -e '.event == "sim" and .schema == 2 and
    ((.model.q_thorax_humerus | map(. * .) | add) - 1 | fabs) < 1e-9 and
    ((.student.q_thorax_humerus | map(. * .) | add) - 1 | fabs) < 1e-9' > /dev/null 2>&1
}
check "sim publishes the true poses of the model and of the student's arm" until_true student_sample
until_true test -e "$tmp/sim/maestro"
"$bin" drive --rig "$rig" --port "$tmp/sim/maestro" --isb 0 90 0 > "$tmp/drive.out" 2>&1
check "drive over the simulated Maestro exits 0" test $? -eq 0
raised() {
  sim_samples | tail -n 1 | jq -e '(.model.isb.elevation_deg - 90 | fabs) < 2' > /dev/null 2>&1
}
check "the model's true pose published by sim is the elevation drive commanded (90 deg)" until_true raised

kill -9 "$broker_pid"
wait "$broker_pid" 2> /dev/null
start_broker "$port" # the same port: the station's URL
subscribe after viewer 'swingspin/lab/#'
reconnected() {
  messages after swingspin/lab/status | tail -n 1 |
    jq -e '.state == "online" and .connects == 2 and .samples_dropped > 0' > /dev/null 2>&1
}
check "the station reconnected by itself; its status counts the samples dropped meanwhile" \
  until_true reconnected
again() { (($(messages after swingspin/lab/sample | wc -l) > 3)); }
check "the samples come again after the restart" until_true again
kill -INT "$sim_pid"
wait "$sim_pid"
check "sim ends with exit 0 after Ctrl-C" test $? -eq 0
check "sim's summary counts what it dropped" \
  grep -q "station lab: [0-9]* samples published, [1-9][0-9]* dropped" "$tmp/sim.err"

e2e_end
