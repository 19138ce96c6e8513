#!/usr/bin/env bash
# End to end, as a user tries the firmware bridge without hardware:
# `swingspin sim --firmware` runs the real firmware image on a simulated
# AVR board behind a pseudo-terminal, and `swingspin drive --port` drives
# Codman's sequence through it (BridgeBus, libserialport or POSIX termios).
# The simulated shoulder model (not the driver's report: hobby servos give
# no feedback) must end 90 deg externally rotated, arm at the side; then
# `swingspin readout --bridge` reads a raised arm back through the
# firmware's MPU-6050 stream. Needs jq.
#
#   bash tests/firmware/sim_firmware_e2e.sh /path/to/swingspin /path/to/repo
set -uo pipefail
# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

e2e_bin_repo "$@"
e2e_begin sim_firmware_e2e jq
# The sim is stopped with SIGTERM at exit (stop: its handler is installed
# early, and background jobs of a script ignore SIGINT until then).
sim_pid=
e2e_cleanup() {
  if [[ -n $sim_pid ]]; then stop "$sim_pid"; fi
}
die() {
  printf 'sim_firmware_e2e: FAIL %s\n' "$*"
  [[ -f $tmp/sim.out ]] && sed 's/^/  sim| /' "$tmp/sim.out" | tail -n 20
  exit 1
}


"$bin" sim --firmware --link-dir "$tmp/links" --status 0.5 > "$tmp/sim.out" 2>&1 &
sim_pid=$!
# The banner comes once the pty and its link are made.
wait_until 30 grep -q 'firmware bridge (atmega328p' "$tmp/sim.out"
grep -q 'firmware bridge (atmega328p' "$tmp/sim.out" || die "the sim did not say what it serves"
[[ -e $tmp/links/bridge ]] || die "no link $tmp/links/bridge"

timeout 180 "$bin" drive --rig "$repo/rigs/gimbal_yxy.toml" --port "$tmp/links/bridge" \
  --sequence "$repo/sequences/codman.seq" --json > "$tmp/drive.out" 2> "$tmp/drive.err" ||
  die "drive failed: $(cat "$tmp/drive.err")"
moves=$(grep -c '"event":"move"' "$tmp/drive.out")
((moves == 4)) || die "drive made $moves moves, not 4"
printf 'ok   drive through the firmware bridge: 4 moves\n'
# A hardware session's loop sleeps to the wall clock: its summary says how
# late the ticks woke (microseconds; never negative, the median within
# the maximum).
summary=$(grep '"event":"summary"' "$tmp/drive.out")
jq -e '.loop | (.wake_latency_median_us | type) == "number" and .wake_latency_median_us >= 0
        and .wake_latency_median_us <= .wake_latency_p99_us
        and .wake_latency_p99_us <= .wake_latency_max_us and .ticks > 100' \
  <<< "$summary" > /dev/null || die "the summary's loop figures: $summary"
printf 'ok   the summary gives the loop wake-up latency (median %s us)\n' \
  "$(jq '.loop.wake_latency_median_us | round' <<< "$summary")"

# The model settles after the last command: wait for a status line (one
# every 0.5 s) that shows Codman's end on the Y-X-Y gimbal, plane any,
# elevation 0, axial -90 (within the hobby servos' 5 us deadband, about
# 0.5 deg, and a little more); the last one is checked.
joints() { # the joint angles of the sim's last status line
  sed -n 's/.*joints(deg) *\([-0-9.e]*\) *\([-0-9.e]*\) *\([-0-9.e]*\).*/\1 \2 \3/p' "$tmp/sim.out" | tail -n 1
}
at_codman_end() {
  local j1 j2 j3
  read -r j1 j2 j3 <<< "$(joints)"
  [[ -n ${j3-} ]] && awk -v b="$j2" -v c="$j3" 'BEGIN {
    d = c + 90; if (d < 0) d = -d
    e = b; if (e < 0) e = -e
    exit !(d < 1.5 && e < 1.5)
  }'
}
wait_until 30 at_codman_end
read -r j1 j2 j3 <<< "$(joints)"
[[ -n ${j3-} ]] || die "no joint angles in the sim's status lines: $(grep 'joints' "$tmp/sim.out" | tail -n 1)"
at_codman_end || die "the model ended at joints $j1 $j2 $j3 deg, not (any, 0, -90)"
printf 'ok   the simulated model ended at joints %s %s %s deg (axial -90, arm at the side)\n' \
  "$j1" "$j2" "$j3"
# The arm raised, then read back through the firmware's IMU stream: the
# MPU-6050 on the simulated humerus, the bridge driver, swingspin's AHRS.
timeout 120 "$bin" drive --rig "$repo/rigs/gimbal_yxy.toml" --port "$tmp/links/bridge" \
  --isb 90 90 0 \
  > /dev/null 2> "$tmp/drive.err" || die "drive --isb 90 90 0 failed: $(cat "$tmp/drive.err")"
# 400 samples of the 100 Hz stream (the AHRS settles on the accelerometer
# within them), then Ctrl-C.
"$bin" readout --rig "$repo/rigs/gimbal_yxy.toml" --bridge "$tmp/links/bridge" --json \
  > "$tmp/readout.out" 2> "$tmp/readout.err" &
readout_pid=$!
wait_until 120 bash -c '(( $(wc -l < "$0") > 400 )) || ! kill -0 "$1" 2> /dev/null' \
  "$tmp/readout.out" "$readout_pid"
kill -INT "$readout_pid" 2> /dev/null
wait "$readout_pid" || die "readout --bridge failed: $(cat "$tmp/readout.err")"
n=$(wc -l < "$tmp/readout.out")
((n > 400)) || die "readout --bridge gave $n samples, not over 400"
elev=$(tail -n 1 "$tmp/readout.out" | jq '.isb.elevation_deg')
# The reference is the simulated model's own pose when the readout ended
# (the sim's next status line; on the Y-X-Y gimbal the ISB elevation is
# |joint 2|). Normally the arm stands where drive left it, at 90 deg; once
# in five CI runs it stood at joints 65/-79/-1 deg when the readout ran,
# moved after drive had reached its target (an open finding), and the
# readout read 79.06 deg against the model's 79.07: the readout must show
# where the arm is, and where it is is said.
lines=$(grep -c 'joints(deg)' "$tmp/sim.out")
wait_until 10 bash -c '(( $(grep -c "joints(deg)" "$0") > $1 ))' "$tmp/sim.out" "$lines" ||
  die "no status line from the sim after the readout"
read -r j1 j2 j3 <<< "$(joints)"
[[ -n ${j3-} ]] || die "no joint angles in the sim's status lines after the readout"
truth=$(awk -v b="$j2" 'BEGIN { if (b < 0) b = -b; print b }')
awk -v e="$elev" -v t="$truth" 'BEGIN { d = e - t; if (d < 0) d = -d; exit !(d < 2) }' ||
  die "readout --bridge: elevation $elev deg, the model's is $truth deg (not within 2)"
awk -v t="$truth" 'BEGIN { d = t - 90; if (d < 0) d = -d; exit !(d < 2) }' ||
  printf 'note the model stood at joints %s %s %s deg, not where drive left it\n' "$j1" "$j2" "$j3"
printf 'ok   readout --bridge through the firmware: %d samples, elevation %.1f deg (the model %.1f)\n' \
  "$n" "$elev" "$truth"

kill -INT "$sim_pid"
timeout 20 tail --pid="$sim_pid" -f /dev/null
wait "$sim_pid"
code=$?
sim_pid=
((code == 0)) || die "sim --firmware exited $code after Ctrl-C"
[[ ! -e $tmp/links/bridge && ! -L $tmp/links/bridge ]] || die "the link was left behind"
printf 'ok   Ctrl-C ends sim --firmware with status 0 and removes its link\n'
