#!/usr/bin/env bash
# End-to-end checks of `swingspin readout`, `replay` and `calibrate`: the
# real binary, run as a user runs it (pipes, files, a pseudo-terminal, the
# simulated devices of `swingspin sim` on pseudo-terminals).
#
#   bash tests/apps/readout_e2e.sh /path/to/swingspin /path/to/repo
#
# Prints one line per check (ok / FAIL with the reason / skip), then a
# summary "readout_e2e: N passed, M failed". Exits 0 when every check
# passed, 1 when any failed, 2 when called wrongly. Needs jq (Debian: jq);
# the terminal checks need script(1) (util-linux).
set -uo pipefail
# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

e2e_bin_repo "$@"
if [[ ! -x $bin ]]; then
  printf 'readout_e2e: %s is not an executable file\n' "$bin" >&2
  exit 1
fi
e2e_begin readout_e2e jq
sim_pid=
e2e_cleanup() {
  if [[ -n $sim_pid ]]; then
    kill -INT "$sim_pid" 2> /dev/null
    wait "$sim_pid" 2> /dev/null
  fi
}

# Largest absolute value in a column of numbers on stdin.
max_abs() {
  awk 'BEGIN { m = 0 } { v = $1 < 0 ? -$1 : $1; if (v > m) m = v } END { printf "%.17g\n", m }'
}
# le A B: A <= B as numbers.
le() {
  awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 <= b + 0) }'
}

# has_line FILE JQ-CONDITION: a complete JSON line of FILE meets the
# condition (a line being written is not read: only those before it).
has_line() {
  jq -n -e "first(inputs | select($2)) | true" "$1" > /dev/null 2>&1
}
# run_until OUT ERR SECONDS JQ-CONDITION COMMAND...: runs the command
# (stdout to OUT, stderr to ERR) until a JSON line of OUT meets the
# condition or it ends, then stops it with SIGINT (Ctrl-C); SECONDS is a
# deadline for a failure. Sets run_status to its exit status.
run_until() {
  local out=$1 err=$2 secs=$3 condition=$4 pid
  shift 4
  "$@" > "$out" 2> "$err" &
  pid=$!
  wait_until "$secs" bash -c '! kill -0 "$0" 2> /dev/null || jq -n -e "first(inputs | select($1)) | true" "$2" > /dev/null 2>&1' \
    "$pid" "$condition" "$out"
  kill -INT "$pid" 2> /dev/null
  wait "$pid"
  run_status=$?
}

rig_maestro=$repo/rigs/gimbal_yxy_maestro.toml

# --- the commands are there ------------------------------------------------------------
help=$("$bin" --help 2>&1)
check "the command line lists readout, replay and calibrate" \
  bash -c '[[ $0 == *readout* && $0 == *replay* && $0 == *calibrate* ]]' "$help"

# --- readout --json on the simulated rig (faster than real time) -----------------------
"$bin" readout --json --pace 0 --duration 13 > "$tmp/live.jsonl" 2> "$tmp/live.err"
status=$?
lines=$(wc -l < "$tmp/live.jsonl")
check "readout --json exits 0 (status $status)" test "$status" -eq 0
check "readout --json: one line per sample at 100 Hz for 13 s ($lines lines)" \
  bash -c '(( $0 >= 1298 && $0 <= 1301 ))' "$lines"
bad=$(jq -c 'select((.t_s|type) != "number" or (.q_thorax_humerus|length) != 4
  or (.q_world_imu|length) != 4 or (.isb.plane_deg|type) != "number"
  or (.isb.elevation_deg|type) != "number" or (.isb.axial_deg|type) != "number"
  or (.isb.singularity|type) != "string" or (.swing_spin.swing_deg|type) != "number"
  or (.swing_spin.spin_defined|type) != "boolean" or (.globe.elevation_deg|type) != "number"
  or (.helical.angle_deg|type) != "number" or (.humerus_axes_thorax.y|length) != 3
  or (.swing_spin|has("swing_axis_thorax")|not) or .schema != 2 or .source != "simulated"
  or (.source_description|type) != "string"
  or (.calibrated|type) != "boolean" or (.stale|type) != "boolean" or .truth == null)' \
  "$tmp/live.jsonl" | wc -l)
check "every JSON line parses and carries the documented keys ($bad bad)" test "$bad" -eq 0
first_q=$(head -1 "$tmp/live.jsonl" | jq -c .q_thorax_humerus)
check "quaternions are w first: the hanging arm is $first_q" test "$first_q" = "[1,0,0,0]"
truth_max=$(jq '.truth.error_deg' "$tmp/live.jsonl" | max_abs)
check "readout matches the rig's pose through Codman's movement (max error $truth_max deg)" \
  le "$truth_max" 1e-6
max_elev=$(jq '.isb.elevation_deg' "$tmp/live.jsonl" | max_abs)
check "the scripted motion raises the arm (highest elevation $max_elev deg)" le 89 "$max_elev"
codman_end=$(jq -s '[.[] | select(.isb.singularity == "arm_at_side" and ((.isb.defined_deg + 90) | fabs) < 1)] | length' "$tmp/live.jsonl")
check "Codman's end pose: at the side, only plane + axial is defined, and it is -90 ($codman_end samples)" \
  bash -c '(( $0 >= 50 ))' "$codman_end"
check "--json keeps stdout for JSON: the summary goes to stderr" \
  grep -q "samples over" "$tmp/live.err"

# --- text lines when stdout is not a terminal ------------------------------------------
"$bin" readout --pace 0 --duration 3 > "$tmp/text.out" 2>&1
status=$?
text_lines=$(grep -c "ISB plane" "$tmp/text.out")
check "readout to a pipe: one line per second ($text_lines lines, status $status)" \
  bash -c '(( $0 == 0 && $1 >= 3 && $1 <= 4 ))' "$status" "$text_lines"
check "readout says it is uncalibrated" grep -q "UNCALIBRATED" "$tmp/text.out"

# --- in a terminal -----------------------------------------------------------------------
if command -v script > /dev/null; then
  script -qfec "$bin readout --duration 2" /dev/null > "$tmp/tty.out" 2>&1
  frames=$(grep -o $'\x1b\\[H' "$tmp/tty.out" | wc -l)
  check "on a terminal the frame is redrawn in place at 20 Hz or more ($frames frames in 2 s)" \
    bash -c '(( $0 >= 40 ))' "$frames"
  check "the cursor is hidden while the display runs" grep -q $'\x1b\\[?25l' "$tmp/tty.out"
  check "no frame clears the whole screen (cursor home + clear to end of line)" \
    bash -c '(( $(grep -o $'"'"'\x1b\\[2J'"'"' "$0" | wc -l) == 1 ))' "$tmp/tty.out"
  display_hz=$(grep -o 'display [0-9.]* Hz (' "$tmp/tty.out" | grep -o '[0-9.]*' | head -1)
  check "the summary measures the refresh rate (${display_hz:-none} Hz)" le 20 "${display_hz:-0}"
  # Ctrl-C once the display runs (its first frame is on the terminal).
  script -qfec "echo \$\$ > $tmp/int.pid; exec $bin readout" /dev/null > "$tmp/int.out" 2>&1 &
  script_pid=$!
  wait_until 30 grep -q $'\x1b\\[H' "$tmp/int.out"
  kill -INT "$(cat "$tmp/int.pid")"
  wait "$script_pid"
  status=$?
  tail_bytes=$(tail -c 400 "$tmp/int.out")
  check "Ctrl-C (SIGINT) exits 0 (status $status)" test "$status" -eq 0
  check "after Ctrl-C the cursor is shown again and the run summarised" \
    bash -c '[[ $0 == *$'"'"'\x1b[?25h'"'"'* && $0 == *stopped* ]]' "$tail_bytes"
else
  skip "terminal checks: script(1) not found"
fi

# --- record, then replay ----------------------------------------------------------------
"$bin" readout --raw --pace 0 --duration 6 --json --record "$tmp/rec.csv" > "$tmp/rec.jsonl" 2> /dev/null
check "readout --record writes the header with units and the calibration used" \
  bash -c 'grep -q "^# units: t_s s; q_\* unit quaternion w,x,y,z" "$0" && grep -q "^# calibration: none" "$0" && grep -q "^# mounting.q_humerus_imu:" "$0"' "$tmp/rec.csv"
rows=$(grep -vc '^#' "$tmp/rec.csv")
samples=$(wc -l < "$tmp/rec.jsonl")
check "every sample is recorded ($((rows - 1)) rows, $samples samples)" test "$((rows - 1))" -eq "$samples"
"$bin" replay "$tmp/rec.csv" --json --speed 0 > "$tmp/replay.jsonl" 2> "$tmp/replay.err"
status=$?
check "replay exits 0 (status $status)" test "$status" -eq 0
diff_max=$(paste <(jq '.isb.plane_deg, .isb.elevation_deg, .isb.axial_deg, .swing_spin.spin_deg' "$tmp/rec.jsonl") \
  <(jq '.isb.plane_deg, .isb.elevation_deg, .isb.axial_deg, .swing_spin.spin_deg' "$tmp/replay.jsonl") |
  awk '{ print $1 - $2 }' | max_abs)
replayed=$(wc -l < "$tmp/replay.jsonl")
check "replay reproduces the recorded angles ($replayed samples, max difference $diff_max deg)" \
  bash -c '(( $0 == $1 )) && awk -v d="$2" "BEGIN { exit !(d < 1e-9) }"' "$replayed" "$samples" "$diff_max"
head -c -7 "$tmp/rec.csv" > "$tmp/cut.csv"
"$bin" replay "$tmp/cut.csv" --speed 0 > "$tmp/cut.out" 2> "$tmp/cut.err"
status=$?
check "a recording cut mid-row replays (status $status) with a warning naming the line" \
  bash -c '(( $0 == 0 )) && grep -q "warning: .*cut.csv:[0-9]*" "$1"' "$status" "$tmp/cut.err"
check "the cut recording replays its complete rows" \
  grep -q "^swingspin replay: $((samples - 1)) samples" "$tmp/cut.out"
start=$(date +%s.%N)
"$bin" replay "$tmp/rec.csv" --speed 4 > /dev/null 2>&1
took=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
# 6 s at 4 times the pace: never under 1.5 s (less a frame); over 6 s it
# would not have sped up (a bound a loaded machine cannot reach by chance).
check "replay keeps the recorded pace (6 s at --speed 4 took $took s: 1.4 to 5 s)" \
  bash -c 'awk -v t="$0" "BEGIN { exit !(t > 1.4 && t < 5.0) }"' "$took"

# --- calibrate a mis-mounted sensor, then read out with it ----------------------------
"$bin" calibrate --mount-error-deg 15 --functional --countdown-s 0 --pace 0 \
  --output "$tmp/cal.toml" > "$tmp/cal.out" 2>&1
status=$?
found=$(grep -o 'mounting found is [0-9.]* deg from the true one' "$tmp/cal.out" | grep -o '[0-9.]* deg' | grep -o '[0-9.]*')
check "calibrate on a mis-mounted simulated sensor exits 0 (status $status)" test "$status" -eq 0
check "calibrate walks through the pose and the movement with progress" \
  bash -c 'grep -q "arm hang at the side with the palm facing in" "$0" && grep -q "forward flexion" "$0" && grep -q "100%" "$0"' "$tmp/cal.out"
check "calibrate recovers the injected 15 deg mounting error within 1 deg (${found:-none} deg)" \
  le "${found:-99}" 1.0
check "the calibration is saved" grep -q '^heading_source = "flexion_axis"' "$tmp/cal.toml"
"$bin" readout --calibration "$tmp/cal.toml" --mount-error-deg 15 --json --pace 0 --duration 13 \
  > "$tmp/calibrated.jsonl" 2> /dev/null
cal_max=$(jq '.truth.error_deg' "$tmp/calibrated.jsonl" | max_abs)
calibrated=$(jq -s 'all(.calibrated)' "$tmp/calibrated.jsonl")
check "with the calibration the readout says calibrated and matches the rig within 1.5 deg ($cal_max deg)" \
  bash -c '[[ $0 == true ]] && awk -v e="$1" "BEGIN { exit !(e < 1.5) }"' "$calibrated" "$cal_max"
"$bin" readout --mount-error-deg 15 --json --pace 0 --duration 3 > "$tmp/uncal.jsonl" 2> /dev/null
uncal_max=$(jq '.truth.error_deg' "$tmp/uncal.jsonl" | max_abs)
check "without it the mis-mounting shows in full ($uncal_max deg)" le 14.9 "$uncal_max"

# --- bad input: a clear message and an exit status ----------------------------------
expect_error() {  # NAME STATUS PATTERN COMMAND...
  local name=$1 want=$2 pattern=$3
  shift 3
  local err got
  err=$("$@" 2>&1 > /dev/null)
  got=$?
  if [[ $got -eq $want && $err == *$pattern* ]]; then
    pass "$name (status $got)"
  else
    fail "$name: status $got (want $want), message: $err"
  fi
}
expect_error "replay of a missing file names it" 1 "$tmp/none.csv" "$bin" replay "$tmp/none.csv"
printf '[calibration]\nformat = 1\npose = 3\n' > "$tmp/bad.toml"
expect_error "a bad calibration file is refused naming file and line" 1 "bad.toml:" \
  "$bin" readout --calibration "$tmp/bad.toml" --duration 1
expect_error "a missing calibration file is refused" 1 "$tmp/nope.toml" \
  "$bin" readout --calibration "$tmp/nope.toml" --duration 1
expect_error "a refresh rate below 20 Hz is a usage error" 2 "--rate-hz" \
  "$bin" readout --rate-hz 5
expect_error "an unknown option is a usage error" 2 "--no-such" "$bin" readout --no-such
expect_error "two sensors named at once are refused" 2 "--port and --hid" \
  "$bin" readout --port /dev/ttyUSB9 --hid
expect_error "a simulated option with a device is refused" 2 "do not apply" \
  "$bin" readout --port /dev/ttyUSB9 --motion still
expect_error "a missing serial port is named" 1 "/dev/swingspin-no-such-port" \
  "$bin" readout --port /dev/swingspin-no-such-port
expect_error "an unknown motion says what is accepted" 1 "codman, circumduction" \
  "$bin" readout --motion no-such-motion
expect_error "a too-short still window is a usage error" 2 "--static-s" \
  "$bin" calibrate --static-s 0.1
printf 'not a recording\n' > "$tmp/garbage.csv"
expect_error "a file that is not a recording is refused" 1 "garbage.csv" \
  "$bin" replay "$tmp/garbage.csv"

# --- Done when: the readout on `swingspin sim`'s BNO055 while drive moves the rig ---------
if [[ -r $rig_maestro ]]; then
  links=$tmp/sim
  "$bin" sim --rig "$rig_maestro" --link-dir "$links" --duration 600 > "$tmp/sim.out" 2>&1 &
  sim_pid=$!
  wait_until 30 test -e "$links/bno055" -a -e "$links/maestro"
  # The readout runs from its first sample (the arm hanging) until it shows
  # the pose drive moved the rig to; then Ctrl-C.
  "$bin" readout --port "$links/bno055" --json > "$tmp/port.jsonl" 2> "$tmp/port.err" &
  readout_pid=$!
  wait_until 30 has_line "$tmp/port.jsonl" 'true'
  timeout 120 "$bin" drive --rig "$rig_maestro" --port "$links/maestro" --isb 90 90 0 > "$tmp/drive.out" 2>&1
  drive_status=$?
  at_pose='(.isb.plane_deg - 90 | fabs) < 1.5 and (.isb.elevation_deg - 90 | fabs) < 1.5 and (.isb.axial_deg | fabs) < 1.5 and .stale == false'
  wait_until 30 bash -c 'tail -n 2 "$0" | head -n 1 | jq -e "$1" > /dev/null 2>&1' "$tmp/port.jsonl" "$at_pose"
  kill -INT "$readout_pid"
  wait "$readout_pid"
  readout_status=$?
  kill -INT "$sim_pid" 2> /dev/null
  wait "$sim_pid" 2> /dev/null
  sim_pid=
  n=$(wc -l < "$tmp/port.jsonl")
  during=$(jq -s 'map(select(.isb.elevation_deg > 10 and .isb.elevation_deg < 80)) | length' "$tmp/port.jsonl")
  last=$(tail -1 "$tmp/port.jsonl" | jq -c '[.isb.plane_deg, .isb.elevation_deg, .isb.axial_deg, .stale]')
  check "readout --port on swingspin sim's BNO055 runs while drive moves the rig (status $readout_status, drive $drive_status, $n samples, $during on the way up)" \
    bash -c '(( $0 == 0 && $1 == 0 && $2 >= 1 ))' "$readout_status" "$drive_status" "$during"
  # The hobby servos stop within their deadband (0.5 deg) of the target.
  check "the live angles reach the driven pose ISB 90 90 0 within 1.5 deg ($last)" \
    bash -c 'jq -e "$1" <<< "$0" > /dev/null' "$(tail -1 "$tmp/port.jsonl")" "$at_pose"
  first=$(head -1 "$tmp/port.jsonl" | jq '.isb.elevation_deg')
  check "and started from the arm hanging (elevation $first deg)" le "${first#-}" 1.5
else
  skip "the sim/drive/readout chain: $rig_maestro not found"
fi

# --- the rig file's [devices.sensor] on swingspin sim's BNO055 ---------------------------
# A temporary copy of the Maestro rig with a [devices.sensor] naming the
# simulated chip's link, placement P0 (not the chip's default P1) and a
# calibration_file beside the rig file (a relative path). Each part runs on
# a fresh `swingspin sim`: a fresh chip, calibrating from scratch.
if [[ -r $rig_maestro ]]; then
  start_sim() { # LINK-DIR
    "$bin" sim --rig "$rig_maestro" --link-dir "$1" --duration 600 --status 0 > "$1.out" 2>&1 &
    sim_pid=$!
    wait_until 30 test -e "$1/bno055"
  }
  stop_sim() {
    kill -INT "$sim_pid" 2> /dev/null
    wait "$sim_pid" 2> /dev/null
    sim_pid=
  }
  sensor_rig() { # FILE LINK [TOML LINE...]: the Maestro rig with a [devices.sensor]
    {
      cat "$rig_maestro"
      printf '\n[devices.sensor]\ndriver = "bno055"\nport = "%s"\nplacement = "P0"\n' "$2"
      printf '%s\n' "${@:3}"
    } > "$1"
  }
  mkdir -p "$tmp/rigdir"
  profile=$tmp/rigdir/chip_profile.txt

  start_sim "$tmp/sim_a"
  sensor_rig "$tmp/rigdir/save.toml" "$tmp/sim_a/bno055" 'calibration_file = "chip_profile.txt"'
  # Until the chip says it is fully calibrated (sys 3, after 3 s of fusion
  # from scratch, 5 s with the magnetometer), then Ctrl-C: the profile is
  # saved as the command ends.
  run_until "$tmp/hw.jsonl" "$tmp/hw.err" 120 '.sensor_calibration == 3' \
    "$bin" readout --rig "$tmp/rigdir/save.toml" --hardware --json --save-bno055-profile
  status=$run_status
  stop_sim
  n=$(wc -l < "$tmp/hw.jsonl")
  levels=$(jq -s -c 'map(.sensor_calibration) | unique' "$tmp/hw.jsonl")
  check "readout --rig FILE --hardware reads the BNO055 the rig file names (status $status, $n samples)" \
    bash -c '(( $0 == 0 && $1 >= 100 ))' "$status" "$n"
  # The simulated chip learns in steps (a level each third of the time).
  check "the fresh chip calibrates from scratch, level by level (levels seen: $levels)" \
    test "$levels" = "[0,1,2,3]"
  check "a calibration_file not saved yet is a warning, not an error" \
    grep -q "chip_profile.txt does not exist yet" "$tmp/hw.err"
  first_cal=$(head -1 "$tmp/hw.jsonl" | jq '.sensor_calibration // 0')
  check "the fresh chip starts uncalibrated (sensor calibration $first_cal)" test "$first_cal" -lt 3
  worst=$(jq '(.q_thorax_humerus[0] | fabs | if . > 1 then 1 else . end | acos) * 2 * 57.29577951308232' \
    "$tmp/hw.jsonl" | max_abs)
  check "with placement P0 the readout still shows the hanging arm (at most $worst deg off)" \
    le "$worst" 1.5
  check "--save-bno055-profile (no file) saves the chip's profile to the rig file's calibration_file" \
    bash -c 'grep -q "^format bno055-calibration-1" "$0" && grep -q "sys 3" "$0"' "$profile"

  start_sim "$tmp/sim_b"
  sensor_rig "$tmp/rigdir/restore.toml" "$tmp/sim_b/bno055" 'calibration_file = "chip_profile.txt"' \
    'mode = "imu"'
  run_until "$tmp/restored.jsonl" "$tmp/restored.err" 120 '.sensor_calibration == 3' \
    "$bin" readout --rig "$tmp/rigdir/restore.toml" --hardware --json
  status=$run_status
  # A restored profile calibrates the simulated chip after 0.2 s of fusion;
  # from scratch it takes 3 s (5 s with the magnetometer). The bound halves
  # the gap from scratch and leaves over a second for a loaded machine to
  # read the chip late.
  calibrated_at=$(jq -s '.[0].t_s as $t0 | [.[] | select(.sensor_calibration == 3)] |
    if length > 0 then .[0].t_s - $t0 | . * 1000 | round / 1000 else 99 end' "$tmp/restored.jsonl")
  check "the rig file's calibration_file is restored into a fresh chip at setup (calibrated ${calibrated_at} s after the first sample, status $status)" \
    bash -c '(( $0 == 0 )) && awk -v t="$1" "BEGIN { exit !(t < 1.5) }"' "$status" "$calibrated_at"
  "$bin" readout --rig "$tmp/rigdir/restore.toml" --port "$tmp/sim_b/bno055" --duration 0.5 \
    > "$tmp/port_rig.out" 2>&1
  check "readout --port P --rig FILE: placement, mode and profile still come from the rig file" \
    bash -c 'grep -qF "BNO055 on $1 (imu, " "$0" && grep -qF "placement P0" "$0" && grep -qF "restored from $2" "$0"' \
    "$tmp/port_rig.out" "$tmp/sim_b/bno055" "$profile"
  "$bin" readout --rig "$tmp/rigdir/restore.toml" --port "$tmp/sim_b/bno055" --bno055-mode ndof \
    --bno055-placement P2 --duration 0.5 > "$tmp/port_cli.out" 2>&1
  check "the command line wins over the rig file (--bno055-mode ndof --bno055-placement P2)" \
    bash -c 'grep -qF "BNO055 on $1 (ndof, " "$0" && grep -qF "placement P2" "$0"' \
    "$tmp/port_cli.out" "$tmp/sim_b/bno055"
  stop_sim
else
  skip "the rig file's [devices.sensor]: $rig_maestro not found"
fi
expect_error "readout --hardware with a rig file without [devices.sensor] names the file and the section" \
  1 "$rig_maestro has no ?devices.sensor? section" "$bin" readout --rig "$rig_maestro" --hardware
expect_error "calibrate --hardware likewise" 1 "has no ?devices.sensor? section" \
  "$bin" calibrate --rig "$rig_maestro" --hardware
expect_error "a BNO055 option without a BNO055 is a usage error" 2 "for a BNO055 only" \
  "$bin" readout --hid --bno055-placement P0
expect_error "a sternum sensor without a humerus device is a usage error" 2 "--two-sensors" \
  "$bin" readout --sternum-port /dev/null
expect_error "mirror likewise" 2 "--two-sensors" "$bin" mirror --sternum-port /dev/null

# --- two real sensors: humerus and sternum BNO055s on swingspin sim, the trunk leaning ------
# The model stands at its zero pose (the arm hanging); the trunk leans 30
# deg forward. The pair reads the arm hanging; the humerus sensor alone
# reads it 30 deg up (against the world's vertical).
if [[ -r $rig_maestro ]]; then
  links=$tmp/sim_two
  "$bin" sim --rig "$rig_maestro" --link-dir "$links" --sternum-sensor --trunk-lean-deg 30 \
    --duration 600 > "$tmp/sim_two.out" 2>&1 &
  sim_pid=$!
  wait_until 30 test -e "$links/bno055" -a -e "$links/sternum_bno055"
  # The links are made before the lines are printed (and flushed).
  check "sim --sternum-sensor prints the two-sensor readout line" \
    wait_until 30 grep -qF -- "--port $links/bno055 --sternum-port $links/sternum_bno055" "$tmp/sim_two.out"
  "$bin" readout --rig "$rig_maestro" --port "$links/bno055" --sternum-port "$links/sternum_bno055" \
    --json --duration 1 > "$tmp/two.jsonl" 2> "$tmp/two.err"
  two_status=$?
  "$bin" readout --rig "$rig_maestro" --port "$links/bno055" --json --duration 1 \
    > "$tmp/one.jsonl" 2> /dev/null
  kill -INT "$sim_pid" 2> /dev/null
  wait "$sim_pid" 2> /dev/null
  sim_pid=
  check "readout --port --sternum-port: exit 0 after --duration" test "$two_status" -eq 0
  check "with the sternum sensor the leaning trunk cancels: the arm reads hanging (< 1 deg)" \
    bash -c "jq -s -e 'length > 50 and ([.[] | .isb.elevation_deg | fabs] | max) < 1' '$tmp/two.jsonl' > /dev/null"
  check "the humerus sensor alone reads the lean (29 to 31 deg up)" \
    bash -c "jq -s -e 'length > 50 and ([.[] | .isb.elevation_deg] | min) > 29 and ([.[] | .isb.elevation_deg] | max) < 31' '$tmp/one.jsonl' > /dev/null"
else
  skip "two real sensors: $rig_maestro not found"
fi

e2e_end
