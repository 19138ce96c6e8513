#!/usr/bin/env bash
# End-to-end checks of the browser view as the commands serve it: the real
# binary, `swingspin demo --web` and `swingspin readout --web`, read over
# HTTP with curl the way the page reads them (/status, /events).
#
#   bash tests/web/web_commands_e2e.sh /path/to/swingspin
#
# One line per check (ok / FAIL), then "web_commands_e2e: N passed, M
# failed". Exits 0 when every check passed, 1 otherwise. Needs curl and jq.
set -uo pipefail
# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

e2e_bin "$@"
e2e_begin web_commands_e2e curl jq

# wait_for FILE PATTERN SECONDS: until a line of FILE matches PATTERN
# (SECONDS is a deadline for a failure, not a time to wait).
wait_for() {
  local i
  for ((i = 0; i < $3 * 10; ++i)); do
    grep -qE "$2" "$1" 2> /dev/null && return 0
    sleep 0.1
  done
  return 1
}

# stream URL STOP SECONDS FILE: the samples the view streams (the data of
# unnamed messages, one JSON object a line; a heartbeat is an `event:
# heartbeat` message) into FILE, up to and with the first sample for which
# the jq condition STOP holds ($n: how many samples so far). SECONDS is a
# deadline for a failure: the checks then see what came.
stream() {
  curl -sN --max-time "$3" "$1events" 2> /dev/null |
    awk '/^event:/ { named = 1; next }
         /^data: / { if (!named) { print substr($0, 7); fflush() } next }
         /^$/ { named = 0 }' |
    jq -c --unbuffered -n \
      "label \$stop | foreach inputs as \$s (0; . + 1; . as \$n | \$s | (., (select($2) | break \$stop)))" \
      > "$4" 2> /dev/null
  return 0
}

# --- demo --web ---------------------------------------------------------------
"$bin" demo --web --web-port 0 --json > "$tmp/demo.out" 2> "$tmp/demo.err" &
demo_pid=$!
pids+=("$demo_pid")
check "demo --web: the start event names the view's URL" \
  wait_for "$tmp/demo.out" '"web_url":"http://127\.0\.0\.1:[0-9]+/"' 30
url=$(head -n 1 "$tmp/demo.out" | jq -r '.web_url // empty')
if [[ -n $url ]]; then
  check "demo --web: it says it waits for a page" \
    wait_for "$tmp/demo.err" 'waiting for a page at http://127\.0\.0\.1:[0-9]+/' 30
  check "demo --web: no move before a page opens" \
    test "$(grep -c '"event":"step"' "$tmp/demo.out")" -eq 0
  # The page opens: the samples until Codman's end pose (the arm hanging,
  # turned 90 deg out). The first is the pose now (a new page gets it at
  # once). Codman's sequence holds the arm 1 s before its first swing, at
  # rig time 1.4 s: a demo that had not waited would raise the arm at most
  # 1.4 s of rig time after any sample; one that waited holds 1 s after
  # the page came, then the sequence's second, so at least 2 s.
  stream "$url" '.swing_spin.swing_deg < 2 and .swing_spin.spin_deg < -80' 90 "$tmp/demo_events"
  n=$(wc -l < "$tmp/demo_events")
  hung=$(jq -s '.[0].t_s as $t0 | (map(select(.q_thorax_humerus[0] < 0.99999)) | .[0].t_s // 1e9) - $t0
                | . * 100 | round / 100' \
    "$tmp/demo_events")
  check "demo --web: the arm waited for the page: it hung as it started for $hung s of rig time after the page came" \
    test "$(jq -n "$hung > 1.8 and $hung < 1e8")" = true
  # Progress during the moves, not only their ends: samples on the way up
  # and down (a few per rise at 60 a second of rig time; a loaded machine
  # may merge some, never all of both).
  moving=$(jq -s 'map(select(.isb.elevation_deg > 2 and .isb.elevation_deg < 88)) | length' \
    "$tmp/demo_events")
  check "demo --web: samples stream while the arm moves ($n samples to Codman's end, $moving on the way up or down)" \
    test "$moving" -ge 2
  check "demo --web: the stream reached Codman's end pose" \
    test "$(tail -n 1 "$tmp/demo_events" | jq '.swing_spin.spin_deg < -80')" = true
  check "demo --web: every sample is schema 2 from the simulated rig, calibrated" \
    test "$(jq -s 'map(select(.schema == 2 and .source == "rig" and
                              .source_description == "simulated rig" and .calibrated))
                   | length' "$tmp/demo_events")" -eq "$n"
  check "demo --web: the samples' rig time only increases" \
    test "$(jq -s '[.[].t_s] as $t | [range(1; $t | length) | select($t[.] < $t[. - 1])]
                   | length' "$tmp/demo_events")" -eq 0
  check "demo --web: the demo runs to its end and the view stays up" \
    wait_for "$tmp/demo.out" '"event":"loop"' 120
  # The view paces the demo to the wall clock: the loop's wake-up latency
  # is measured (a number), where the unpaced demo below has none.
  check "demo --web: the loop event gives the ticks' wake-up latency" \
    test "$(grep '"event":"loop"' "$tmp/demo.out" |
            jq '(.wake_latency_p99_us | type) == "number" and .wake_latency_p99_us >= 0')" = true
  status=$(curl -s --max-time 30 "${url}status")
  check "demo --web: /status after the demo ($status)" \
    test "$(jq -r '.schema' <<< "$status")" = 2
  # The last pose stays on the page: a new page gets it at once, the axial
  # angle near -90 (Codman's end).
  stream "$url" 'true' 30 "$tmp/demo_last"
  check "demo --web: the page shows Codman's end pose (axial about -90 deg)" \
    test "$(tail -n 1 "$tmp/demo_last" | jq '(.isb.axial_deg + 90 | fabs) < 3 or
            (.swing_spin.spin_deg + 90 | fabs) < 3')" = true
fi
kill -INT "$demo_pid"
timeout 20 tail --pid="$demo_pid" -f /dev/null
wait "$demo_pid"
check "demo --web: Ctrl-C ends it with status 0" test $? -eq 0
pids=()

# --- an unpaced demo -----------------------------------------------------------------
# As fast as the simulated clock goes: no wake-up to be late, so null.
timeout 60 "$bin" demo --json > "$tmp/fast.out" 2> "$tmp/fast.err"
check "demo --json (not paced): the loop's wake-up latency is null" \
  test "$(grep '"event":"loop"' "$tmp/fast.out" |
          jq '.wake_latency_median_us == null and .ticks > 100 and .speedup > 1')" = true

# --- the view's options -----------------------------------------------------------
timeout 20 "$bin" demo --web-address 0.0.0.0 --web-port 0 > /dev/null 2> "$tmp/remote.err"
code=$?
check "demo --web-address 0.0.0.0 without --web-allow-remote fails (status $code)" \
  test "$code" -eq 1
check "  ... and the message names the option" grep -q -- '--web-address 0.0.0.0' "$tmp/remote.err"

# --- readout --web ------------------------------------------------------------------
"$bin" readout --json --duration 8 --web --web-port 0 > "$tmp/readout.out" \
  2> "$tmp/readout.err" &
readout_pid=$!
pids+=("$readout_pid")
check "readout --web: says where the view is" \
  wait_for "$tmp/readout.err" 'the browser view is at http://127\.0\.0\.1:[0-9]+/' 30
url=$(grep -oE 'http://127\.0\.0\.1:[0-9]+/' "$tmp/readout.err" | head -n 1)
if [[ -n $url ]]; then
  # Eleven samples, or what came until the readout ended.
  stream "$url" '$n >= 11' 30 "$tmp/readout_events"
  n=$(wc -l < "$tmp/readout_events")
  check "readout --web: samples stream ($n of 11 before it ended)" test "$n" -ge 11
  check "readout --web: they carry the ISB angles" \
    test "$(jq -s 'map(select(.isb.elevation_deg != null)) | length' \
      "$tmp/readout_events")" -eq "$n"
fi
wait "$readout_pid"
check "readout --web: ends after its duration with status 0" test $? -eq 0
pids=()
check "readout --web: the JSON lines on stdout are untouched" \
  test "$(jq -s 'length' "$tmp/readout.out")" -gt 10

e2e_end
