#!/usr/bin/env bash
# End to end: `swingspin mirror --mqtt URL --from STATION`, a student's
# sensor published by one process (`readout --mqtt --station`, the
# simulated student arm) driving the simulated model in another through a
# real mosquitto (passwords, an ACL).
#  - the model tracks the remote arm within 1.5x of the in-process mirror's
#    rms error, measured here on the same rig, motion and machine;
#  - a lost stream (the station killed with SIGKILL: its last will) is a
#    lost link: the model holds and never follows again;
#  - that mirror publishing as a station (--station) says so in events;
#  - nothing but --from reads a remote sensor: --from with a local sensor
#    or a simulated rig's option is a usage error.
#
#   bash tests/mqtt/mqtt_mirror_e2e.sh /path/to/swingspin /path/to/repo
#
# (jq -e with select() says true for no input at all: the waits use
# jq -s any().) Synchronised on output (a status seen, a JSON line with a
# state), never on
# sleeps; every wait has a 60 s hang guard.
set -uo pipefail
(($# == 2)) || {
  printf 'usage: bash %s /path/to/swingspin /path/to/repo\n' "$0" >&2
  exit 2
}
bin=$1
repo=$2
# shellcheck source=tests/mqtt/e2e_lib.sh
source "$(dirname "$0")/e2e_lib.sh"
e2e_start mqtt_mirror_e2e
add_user arm1 secret1 'topic readwrite swingspin/arm1/#'
add_user model modelpw 'topic read swingspin/#' 'topic readwrite swingspin/model1/#'
add_user viewer viewpw 'topic read swingspin/#'
start_broker

rig=$repo/rigs/gimbal_yxy_maestro.toml
duration=6

# --- the reference: the same mirror in process -------------------------------------
"$bin" mirror --rig "$rig" --motion circumduction --duration "$duration" --json \
  > "$tmp/inproc.jsonl" 2> "$tmp/inproc.err"
check "in process: exit 0" test $? -eq 0

# --- the student's arm published by another process --------------------------------
subscribe status viewer swingspin/arm1/status
"$bin" readout --json --rig "$rig" --motion circumduction --mqtt "$url" --station arm1 \
  --mqtt-credentials "$tmp/arm1.cred" > "$tmp/arm.jsonl" 2> "$tmp/arm.err" &
arm_pid=$!
pids+=("$arm_pid")
online() { messages status swingspin/arm1/status | jq -s -e 'any(.[]; .state == "online")' > /dev/null; }
check "the student's station is online" until_true online

"$bin" mirror --rig "$rig" --mqtt "$url" --from arm1 --mqtt-credentials "$tmp/model.cred" \
  --duration "$duration" --json > "$tmp/remote.jsonl" 2> "$tmp/remote.err"
status=$?
check "over the broker: exit 0 after --duration" test "$status" -eq 0
check "over the broker: the student is the remote station" \
  grep -q "student: station arm1 on $url" "$tmp/remote.jsonl" "$tmp/remote.err"
compare() {
  python3 - "$tmp/inproc.jsonl" "$tmp/remote.jsonl" << 'PY'
import json, sys
def summary(path):
    lines = [json.loads(l) for l in open(path) if l.startswith("{")]
    s = [l for l in lines if l.get("event") == "summary"]
    if not s:
        sys.exit(f"{path}: no summary")
    following = [l for l in lines if l.get("event") == "mirror" and l["state"] == "following"]
    return s[-1], following
inproc, _ = summary(sys.argv[1])
remote, following = summary(sys.argv[2])
print(f"in process: rms {inproc['rms_error_deg']:.2f} deg, max {inproc['max_error_deg']:.2f}, "
      f"{inproc['samples']} samples; over the broker: rms {remote['rms_error_deg']:.2f} deg, "
      f"max {remote['max_error_deg']:.2f}, {remote['samples']} samples, {remote['holds']} holds")
# The student moved: at 100 Hz for the duration, most samples arrived.
if remote["samples"] < 0.8 * inproc["samples"]:
    sys.exit("too few samples over the broker")
if len(following) < 30:
    sys.exit(f"only {len(following)} reports following")
if not 0.0 < inproc["rms_error_deg"] < 10.0:
    sys.exit("the in-process reference is implausible")
if remote["rms_error_deg"] > 1.5 * inproc["rms_error_deg"]:
    sys.exit("the tracking over the broker is not within 1.5x of the in-process one")
# The latency is counted: the reported ages are those of the samples.
ages = [l["age_s"] for l in following if l["age_s"] is not None]
if not ages or max(ages) > 0.25:
    sys.exit(f"ages {max(ages) if ages else None}")
PY
}
check "over the broker: tracking within 1.5x of the in-process rms error" compare
check "the student's station is still running" kill -0 "$arm_pid"

# --- a lost stream: the model holds ------------------------------------------------
# This one also publishes as station model1: its state changes are events.
subscribe model1 viewer swingspin/model1/event
"$bin" mirror --rig "$rig" --mqtt "$url" --from arm1 --station model1 \
  --mqtt-credentials "$tmp/model.cred" --json > "$tmp/lost.jsonl" 2> "$tmp/lost.err" &
mirror_pid=$!
pids+=("$mirror_pid")
following() { jq -s -e 'any(.[]; .event == "mirror" and .state == "following")' "$tmp/lost.jsonl" > /dev/null 2>&1; }
check "the second mirror follows the remote arm" until_true following
{
  kill -KILL "$arm_pid"
  wait "$arm_pid"
} 2> /dev/null
holding() {
  jq -s -e 'any(.[]; .event == "mirror" and .state == "holding" and .hold_reason == "link_lost")' \
    "$tmp/lost.jsonl" > /dev/null 2>&1
}
check "the station killed: the model holds (link lost, its last will)" until_true holding ||
  jq -c '[.state, .hold_reason]' "$tmp/lost.jsonl" | uniq -c >&2
# Ten more reports after the hold: still holding, the joints at rest.
mirror_lines() { jq -s -c '[.[] | select(.event == "mirror")]' "$tmp/lost.jsonl" 2> /dev/null; }
ten_after_hold() {
  mirror_lines | jq -e '(map(.state == "holding" and .hold_reason == "link_lost") | index(true)) as $i
    | $i != null and (length - $i) >= 12' > /dev/null 2>&1
}
until_true ten_after_hold
kill -INT "$mirror_pid"
wait "$mirror_pid"
check "the mirror ends on Ctrl-C with exit 0" test $? -eq 0
still_after_hold() {
  mirror_lines | jq -e '(map(.state == "holding" and .hold_reason == "link_lost") | index(true)) as $i
    | $i != null and (.[$i:] | all(.state != "following"))
    and (.[-1].model.joints_deg == .[-2].model.joints_deg)' > /dev/null
}
check "after the loss the model never follows and comes to rest" still_after_hold
followed_then_held() {
  messages model1 swingspin/model1/event | jq -r '.event + ":" + (.hold_reason // "")' |
    tr '\n' ' ' | grep -q 'following: .*holding:link_lost'
}
check "the mirror's station published following, then holding (link lost)" \
  until_true followed_then_held

# --- only --from reads a remote sensor ----------------------------------------------
"$bin" mirror --mqtt "$url" --from arm1 --motion flexion --duration 1 > /dev/null 2> "$tmp/u1.err"
check "--from with a simulated rig's option is a usage error (2)" test $? -eq 2
"$bin" mirror --mqtt "$url" --from arm1 --port /dev/null --duration 1 > /dev/null 2> "$tmp/u2.err"
check "--from with a local sensor is a usage error (2), saying why" \
  bash -c "test $? -eq 2 && grep -q 'not both' '$tmp/u2.err'"
"$bin" mirror --from arm1 --duration 1 > /dev/null 2> "$tmp/u3.err"
check "--from without --mqtt is a usage error (2)" test $? -eq 2

e2e_end
