#!/usr/bin/env bash
# End to end: `swingspin drive --mqtt URL --station NAME` publishing through
# a real mosquitto (passwords, an ACL), read by Debian's mosquitto_sub as
# the independent client:
#  - the retained status says what the station is (drive, its rig);
#  - each move is an event (QoS 1), and the end of a move the pose reached;
#  - Ctrl-C during a wait (the e-stop path) is a "stop" event that says
#    what happened, acknowledged by the broker, and the station then says
#    offline itself;
#  - the model's pose while it moves is published as samples.
#
#   bash tests/mqtt/mqtt_station_e2e.sh /path/to/swingspin
#
# Synchronised on the messages seen, never on sleeps; every wait has a 60 s
# hang guard.
set -uo pipefail
# shellcheck source=tests/mqtt/e2e_lib.sh
source "$(dirname "$0")/e2e_lib.sh"
e2e_bin "$@"
e2e_start mqtt_station_e2e
add_user bench1 secret1 'topic readwrite swingspin/bench1/#'
add_user viewer viewpw 'topic read swingspin/#'
start_broker

subscribe all viewer 'swingspin/bench1/#'
# One move, then a long wait: Ctrl-C comes during the wait.
printf 'label raise\nswing 0 0 1 90\nwait 600\nlabel down\nhome\n' > "$tmp/long.seq"
"$bin" drive --realtime --sequence "$tmp/long.seq" --json --mqtt "$url" --station bench1 \
  --mqtt-credentials "$tmp/bench1.cred" > "$tmp/drive.jsonl" 2> "$tmp/drive.err" &
drive_pid=$!
pids+=("$drive_pid")
events() { messages all swingspin/bench1/event; }
reached() { events | jq -s -e 'any(.[]; .event == "reached" and .label == "raise")' > /dev/null 2>&1; }
check "the move and the pose it reached are events" until_true reached
kill -INT "$drive_pid"
wait "$drive_pid"
status=$?
check "Ctrl-C ends drive with exit 1" test "$status" -eq 1
stopped() { events | jq -s -e 'any(.[]; .event == "stop" and (.message | test("Ctrl-C")))' > /dev/null 2>&1; }
check "Ctrl-C is a stop event saying what happened" until_true stopped
check "the broker acknowledged the three events (QoS 1)" \
  grep -q "station bench1: [0-9]* samples published, 0 dropped, .* 3 events acknowledged" \
  "$tmp/drive.err"
check "the events come in order: move, reached, stop" \
  bash -c "grep '^swingspin/bench1/event ' '$tmp/all.out' | cut -d' ' -f2- | jq -r .event | tr '\n' ' ' | grep -qx 'move reached stop '"
offline() { messages all swingspin/bench1/status | tail -n 1 | jq -e '.state == "offline"' > /dev/null 2>&1; }
check "the station says offline at its end" until_true offline
check "the status said what the station is (drive, its rig)" \
  bash -c "grep '^swingspin/bench1/status ' '$tmp/all.out' | cut -d' ' -f2- | head -n 1 | \
           jq -e '.state == \"online\" and .command == \"drive\" and (.rig | endswith(\".toml\"))' > /dev/null"
check "the model's pose was published as samples (unit quaternions)" \
  bash -c "grep '^swingspin/bench1/sample ' '$tmp/all.out' | cut -d' ' -f2- | \
           jq -s -e 'length > 3 and all(.[]; .event == \"model\" and ((.q_thorax_humerus | map(. * .) | add) - 1 | fabs) < 1e-9)' > /dev/null"

# A topic outside the ACL: viewer may only read.
"$bin" drive --isb 0 30 0 --mqtt "$url" --station bench1 --mqtt-credentials "$tmp/viewer.cred" \
  > /dev/null 2> "$tmp/acl.err"
check "a station name outside the user's ACL is said clearly" \
  grep -q "Not authorized" "$tmp/acl.err"

e2e_end
