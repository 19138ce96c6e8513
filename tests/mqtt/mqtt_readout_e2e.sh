#!/usr/bin/env bash
# End to end: `swingspin readout --mqtt` against a real mosquitto (started
# here on a free loopback port, passwords and an ACL), read by Debian's
# mosquitto_sub as the independent client.
#  - every sample published equals the readout's own --json line (the one
#    encoder), with "utc" added;
#  - the retained status says online, and the broker's last will says
#    offline when the station is killed with SIGKILL;
#  - a wrong password and a bad URL are refused with a clear error.
#
#   bash tests/mqtt/mqtt_readout_e2e.sh /path/to/swingspin
#
# Synchronised on output (the subscriber's SUBACK, a message seen), never
# on sleeps; every wait has a 60 s hang guard.
set -uo pipefail

# shellcheck source=tests/mqtt/e2e_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/e2e_lib.sh"
e2e_bin "$@"
e2e_start mqtt_readout_e2e
add_user lab1 secret1 'topic readwrite swingspin/lab1/#'
add_user viewer viewpw 'topic read swingspin/#'
start_broker
printf 'lab1\nwrong\n' > "$tmp/wrong.cred"
count_at_least() { (($(messages "$1" "$2" | wc -l) >= $3)); }

# --- samples: the same as the --json lines -----------------------------------------
subscribe samples viewer swingspin/lab1/sample
"$bin" readout --json --duration 1.5 --mqtt "$url" --station lab1 \
  --mqtt-credentials "$tmp/lab1.cred" > "$tmp/lines.json" 2> "$tmp/readout.err"
status=$?
check "readout --mqtt exits 0" test "$status" -eq 0
n=$(wc -l < "$tmp/lines.json")
check "readout wrote samples ($n lines)" test "$n" -gt 50
check "the summary counts what was published" \
  grep -q "station lab1: $n samples published, 0 dropped" "$tmp/readout.err"
until_true count_at_least samples swingspin/lab1/sample "$n"
messages samples swingspin/lab1/sample | jq -c 'del(.utc)' > "$tmp/published.json"
jq -c . "$tmp/lines.json" > "$tmp/lines.norm.json"
check "every published sample equals its --json line" cmp -s "$tmp/published.json" "$tmp/lines.norm.json"
check "each published sample carries a UTC time" \
  bash -c "messages() { grep '^swingspin/lab1/sample ' '$tmp/samples.out' | cut -d' ' -f2-; }; \
           messages | jq -e 'select((.utc | test(\"^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9:.]{12}Z\$\")) | not)' \
           | grep -q . && exit 1 || exit 0"

# --- status retained, and the last will on SIGKILL -------------------------------
subscribe status viewer swingspin/lab1/status
"$bin" readout --json --mqtt "$url" --station lab1 --mqtt-credentials "$tmp/lab1.cred" \
  > "$tmp/station.json" 2> "$tmp/running.err" &
station_pid=$!
pids+=("$station_pid")
online() { messages status swingspin/lab1/status | jq -s -e 'any(.[]; .state == "online")' > /dev/null; }
offline() { messages status swingspin/lab1/status | tail -n 1 | jq -e '.state == "offline"' > /dev/null; }
check "the status says online, with the source" until_true online
check "the status names the command and the rig" \
  bash -c "grep '^swingspin/lab1/status ' '$tmp/status.out' | cut -d' ' -f2- | tail -n 1 | \
           jq -e '.command == \"readout\" and (.rig | endswith(\".toml\")) and (.source | length > 0)' > /dev/null"

# --- another machine reads the station: readout --from ----------------------------
printf 'viewer\nviewpw\n' > "$tmp/viewer.cred"
# Until it has read 60 samples (a count, not a time: on a loaded machine
# the station publishes fewer a second), then SIGTERM as a user's Ctrl-C.
"$bin" readout --json --mqtt "$url" --from lab1 \
  --mqtt-credentials "$tmp/viewer.cred" > "$tmp/reader.json" 2> "$tmp/reader.err" &
reader_pid=$!
pids+=("$reader_pid")
lines_at_least() { (($(wc -l < "$1") >= $2)); }
until_true lines_at_least "$tmp/reader.json" 60
kill -TERM "$reader_pid"
wait "$reader_pid"
status=$?
check "readout --from ends on a stop signal with exit 0" test "$status" -eq 0
m=$(wc -l < "$tmp/reader.json")
check "readout --from read samples ($m)" test "$m" -ge 60
# The reader's readout of each sample equals the station's own readout of
# it (the same rig file and the same nominal mounting, the station's world).
compare_readouts() {
  python3 - "$tmp/station.json" "$tmp/reader.json" << 'PY'
import json, sys
station = {}
for line in open(sys.argv[1]):
    j = json.loads(line)
    station[j["t_s"]] = j
matched = 0
for line in open(sys.argv[2]):
    r = json.loads(line)
    s = station.get(r["t_s"])
    if s is None:
        continue
    matched += 1
    for k in ("plane_deg", "elevation_deg", "axial_deg"):
        if abs(r["isb"][k] - s["isb"][k]) > 1e-6:
            sys.exit(f"t_s {r['t_s']}: {k} {r['isb'][k]} read, {s['isb'][k]} at the station")
    if r["source"] != "mqtt":
        sys.exit(f"source {r['source']}")
if matched < 50:
    sys.exit(f"only {matched} samples matched")
PY
}
check "readout --from agrees with the station's own readout" compare_readouts
"$bin" readout --json --duration 1 --mqtt "$url" --from nobody \
  --mqtt-credentials "$tmp/viewer.cred" > /dev/null 2> "$tmp/nobody.err"
check "readout --from a station that is not there says so" grep -q "station nobody.*has no status" "$tmp/nobody.err"

kill -KILL "$station_pid"
wait "$station_pid" 2> /dev/null
check "the last will says offline after kill -9" until_true offline
retained=$(mosquitto_sub -h 127.0.0.1 -p "$port" -u viewer -P viewpw -t swingspin/lab1/status -C 1 -W 30)
check "the retained status is offline" test "$(jq -r .state <<< "$retained")" = offline

# --- refusals ------------------------------------------------------------------------
"$bin" readout --json --duration 0.2 --mqtt "$url" --station lab1 \
  --mqtt-credentials "$tmp/wrong.cred" > /dev/null 2> "$tmp/wrong.err"
status=$?
check "a wrong password exits 1" test "$status" -eq 1
check "a wrong password says what to check" grep -q "refused station lab1.*password" "$tmp/wrong.err"
"$bin" readout --json --duration 0.2 --mqtt "tcp://127.0.0.1:$port" --station lab1 \
  > /dev/null 2> "$tmp/url.err"
status=$?
check "a bad URL is a usage error (exit 2)" test "$status" -eq 2
check "a bad URL names the option" grep -q -- "--mqtt tcp://" "$tmp/url.err"
"$bin" readout --json --duration 0.2 --mqtt "$url" > /dev/null 2> "$tmp/nostation.err"
status=$?
check "--mqtt without --station is a usage error" test "$status" -eq 2

e2e_end
