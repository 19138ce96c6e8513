#!/usr/bin/env bash
# End to end: `swingspin view --mqtt URL`, the class view, fed through a
# real mosquitto (passwords, an ACL) by Debian's mosquitto_pub as the
# independent publisher, read on its HTTP event stream (/events) by curl:
#  - each station's sample reaches the stream unchanged, with its name;
#  - a station whose last will fires (its client killed with -9) is
#    marked offline;
#  - a station that stops sending is marked stale (after 3 of its periods
#    plus 0.1 s), and live again when a sample comes;
#  - garbage, a wrong schema and a huge payload are dropped and counted,
#    and the view goes on; the page is served at /;
#  - a wrong password is refused with a clear error.
#
#   bash tests/mqtt/mqtt_view_e2e.sh /path/to/swingspin
#
# Synchronised on the messages seen, never on sleeps; every wait has a 60 s
# hang guard.
set -uo pipefail
# shellcheck source=tests/mqtt/e2e_lib.sh
source "$(dirname "$0")/e2e_lib.sh"
e2e_bin "$@"
e2e_start mqtt_view_e2e
command -v curl > /dev/null || {
  printf 'mqtt_view_e2e: curl is needed (Debian: apt-get install curl)\n' >&2
  exit 1
}
add_user lab1 secret1 'topic readwrite swingspin/lab1/#'
add_user lab2 secret2 'topic readwrite swingspin/lab2/#'
add_user teacher teachpw 'topic read swingspin/#'
start_broker

pub() { # pub USER TOPIC PAYLOAD [ARGS...]
  local user=$1 topic=$2 payload=$3
  shift 3
  mosquitto_pub -h 127.0.0.1 -p "$port" -u "$user" -P "$(sed -n 2p "$tmp/$user.cred")" -V 5 \
    -q 1 -t "$topic" -m "$payload" "$@"
}

web_port=$(free_port)
"$bin" view --mqtt "$url" --mqtt-credentials "$tmp/teacher.cred" --web-port "$web_port" \
  2> "$tmp/view.err" &
view_pid=$!
pids+=("$view_pid")
check "the view says where its page is" \
  until_true grep -q "the class view at http://127.0.0.1:$web_port/" "$tmp/view.err"

curl -sN "http://127.0.0.1:$web_port/events" > "$tmp/events.txt" 2> /dev/null &
pids+=($!)
until_true grep -q '^: swingspin browser view' "$tmp/events.txt"
curl -s "http://127.0.0.1:$web_port/" > "$tmp/page.html"
check "the page at / is the class page" grep -q 'swingspin: the class' "$tmp/page.html"

# The stream's messages, one JSON object a line.
stream() { grep '^data: ' "$tmp/events.txt" | cut -c7-; }
seen() { stream | jq -s -e "any(.[]; $1)" > /dev/null 2>&1; }

pub lab1 swingspin/lab1/status \
  '{"schema":2,"station":"lab1","state":"online","command":"readout","rate_hz":1,"source":"simulated rig"}' -r
sample1='{"schema":2,"t_s":1.5,"stale":false,"source":"simulated","q_thorax_humerus":[0.9238795325112867,0,0,0.3826834323650898],"isb":{"plane_deg":0,"elevation_deg":45,"axial_deg":0,"singular":false,"singularity":"none"},"utc":"2026-12-24T03:00:00.000Z"}'
pub lab1 swingspin/lab1/sample "$sample1"
check "a station's sample reaches the page with its name" until_true seen '.station == "lab1" and .t_s == 1.5'
check "the sample is the station's object unchanged, plus its name" \
  bash -c "grep '^data: ' '$tmp/events.txt' | cut -c7- | jq -c 'select(.station == \"lab1\" and .t_s == 1.5)' | head -n 1 | \
           jq -e --argjson want '$sample1' '. == (\$want + {station: \"lab1\"})' > /dev/null"
check "the station is live with what its status said" \
  until_true seen '.view == "station" and .station == "lab1" and .state == "live" and .command == "readout" and .rate_hz == 1'
# No sample since: at 1 Hz, stale 3.1 s after the last one (long enough that
# a loaded machine cannot skip the "live" before it).
check "a station that stops sending is marked stale" \
  until_true seen '.view == "station" and .station == "lab1" and .state == "stale"'
pub lab1 swingspin/lab1/sample "${sample1/\"t_s\":1.5/\"t_s\":1.6}"
live_again() {
  stream | jq -s -e 'map(select(.view == "station" and .station == "lab1")) | .[-1].state == "live"' > /dev/null 2>&1
}
check "a new sample makes it live again" until_true live_again

# lab2 publishes from a client that has a last will, then vanishes.
mkfifo "$tmp/lab2.fifo"
mosquitto_pub -h 127.0.0.1 -p "$port" -u lab2 -P secret2 -V 5 -t swingspin/lab2/sample -l \
  --will-topic swingspin/lab2/status --will-payload '{"schema":2,"station":"lab2","state":"offline"}' \
  --will-retain --will-qos 1 < "$tmp/lab2.fifo" > "$tmp/lab2.out" 2>&1 &
lab2_pid=$!
pids+=("$lab2_pid")
exec 4> "$tmp/lab2.fifo"
pub lab2 swingspin/lab2/status '{"schema":2,"station":"lab2","state":"online","rate_hz":100}' -r
printf '%s\n' "${sample1/\"t_s\":1.5/\"t_s\":7.25}" >&4
check "a second station's sample reaches the page with its name" \
  until_true seen '.station == "lab2" and .t_s == 7.25'
kill -9 "$lab2_pid"
wait "$lab2_pid" 2> /dev/null
exec 4>&-
check "a station whose last will fires is marked offline" \
  until_true seen '.view == "station" and .station == "lab2" and .state == "offline"'

# Garbage, a wrong schema, a huge payload: dropped, counted, the view goes on.
pub lab1 swingspin/lab1/sample 'not json at all'
pub lab1 swingspin/lab1/sample '{"t_s":2,"q_thorax_humerus":[2,0,0,0]}'
pub lab1 swingspin/lab1/event '{"no":"event name"}'
head -c 200000 /dev/zero | tr '\0' 'x' > "$tmp/huge"
mosquitto_pub -h 127.0.0.1 -p "$port" -u lab1 -P secret1 -V 5 -q 1 -t swingspin/lab1/sample -f "$tmp/huge"
pub lab1 swingspin/lab1/event '{"event":"fault","message":"sensor unplugged"}'
check "an event reaches the page with its station" \
  until_true seen '.view == "event" and .station == "lab1" and .event == "fault" and .message == "sensor unplugged"'
check "bad messages are dropped and counted" until_true seen '.view == "roster" and .rejected >= 4'
check "nothing bad reached the page as a sample" \
  bash -c "! grep '^data: ' '$tmp/events.txt' | cut -c7- | jq -e 'select(.view == null and .station != null and .t_s == 2)' > /dev/null 2>&1"
check "the view is still running" kill -0 "$view_pid"

kill -INT "$view_pid"
wait "$view_pid"
status=$?
check "Ctrl-C ends the view with exit 0" test "$status" -eq 0
check "the view's summary counts what it dropped" \
  grep -Eq 'swingspin view: 2 stations, [0-9]+ messages received, [0-9]+ shown, [4-9] rejected' "$tmp/view.err"

"$bin" view --mqtt "$url" --mqtt-credentials <(printf 'teacher\nwrong\n') --web-port 0 \
  2> "$tmp/wrong.err"
status=$?
check "a wrong password is refused (exit 1)" test "$status" -eq 1
check "... saying what to check" grep -q "check the user name and password" "$tmp/wrong.err"

e2e_end
