#!/usr/bin/env bash
# End-to-end checks of `swingspin drive --recording` with the real binary on
# the in-process simulated rig: a recording made by `readout --record`
# (the simulated rig's circumduction) is checked (--check: what is slowed,
# nothing moved) and played, at the recorded pace and faster; a `mirror
# --record` file (the model's columns) reads back; bad input is refused
# before anything moves.
#
#   bash tests/apps/playback_e2e.sh /path/to/swingspin /path/to/repo
#
# Prints one line per check (ok / FAIL), then "playback_e2e: N passed, M
# failed"; exits 0 when every check passed. Needs jq. Everything runs on the
# simulated clock: nothing waits for time to pass.
set -uo pipefail
# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

e2e_bin_repo "$@"
e2e_begin playback_e2e jq

rig=$repo/rigs/gimbal_yxy.toml
rec=$tmp/circ.csv
"$bin" readout --rig "$rig" --motion circumduction --duration 4 --record "$rec" --json \
  > /dev/null 2> "$tmp/rec.err"
check "readout --record writes a recording" test -s "$rec"
rows=$(grep -c '^[0-9]' "$rec")

"$bin" drive --rig "$rig" --recording "$rec" --check --json > "$tmp/check.jsonl" 2> "$tmp/check.err"
check "--check: exit status 0" test $? -eq 0
check "--check: one playback_check event with every row, calibrated as recorded" \
  bash -c "jq -e --argjson rows $rows '.event == \"playback_check\" and .rows == \$rows and .calibrated and .speed == 1 and (.clamped | length) == 0' '$tmp/check.jsonl' > /dev/null"
check "--check: the planned peaks are within the rig's limits" \
  bash -c "jq -e '[range(3) as \$i | .peak_speed_deg_s[\$i] <= .max_speed_deg_s[\$i] and .peak_accel_deg_s2[\$i] <= .max_accel_deg_s2[\$i] * (1 + 1e-9)] | all' '$tmp/check.jsonl' > /dev/null"

"$bin" drive --rig "$rig" --recording "$rec" --check --speed 4 --json > "$tmp/fast.jsonl" 2> /dev/null
check "--check --speed 4: slowed somewhere, each span below 4x, and shorter than at 1x" \
  bash -c "jq -e '(.slowed | length) > 0 and ([.slowed[] | .pace < 4] | all)' '$tmp/fast.jsonl' > /dev/null && test \$(jq -n --slurpfile a '$tmp/fast.jsonl' --slurpfile b '$tmp/check.jsonl' '\$a[0].playback_s < \$b[0].playback_s')  = true"

"$bin" drive --rig "$rig" --recording "$rec" --check > "$tmp/check.txt" 2>&1
check "--check in words: says nothing moved" grep -q 'nothing moved' "$tmp/check.txt"

"$bin" drive --rig "$rig" --recording "$rec" --speed 2 --json > "$tmp/play.jsonl" 2> "$tmp/play.err"
check "played at 2x: exit status 0" test $? -eq 0
# The last row's recorded ISB angles, against where the model ended.
IFS=, read -r -a last < <(grep '^[0-9]' "$rec" | tail -n 1)
check "played: the model ends at the recording's last pose (ISB within 1.5 deg)" \
  bash -c "tail -n 1 '$tmp/play.jsonl' | jq -e --argjson p ${last[18]} --argjson e ${last[19]} '.event == \"summary\" and ((.end.isb.plane_deg - \$p) | fabs) < 1.5 and ((.end.isb.elevation_deg - \$e) | fabs) < 1.5' > /dev/null"

# mirror --record: the student's rows with the model's columns, read back by
# replay and by drive --recording; an existing file is kept unless --force.
mrec=$tmp/mirror.csv
"$bin" mirror --duration 2 --record "$mrec" --json > "$tmp/mirror.jsonl" 2> "$tmp/mirror.err"
check "mirror --record: exit status 0" test $? -eq 0
check "mirror --record: the model's columns after the readout's" \
  grep -q '^t_s,.*,spin_deg,model_q_thorax_humerus_w,model_q_thorax_humerus_x,model_q_thorax_humerus_y,model_q_thorax_humerus_z$' "$mrec"
check "mirror --record: every sample, each with the model's pose (four numbers)" \
  bash -c "n=\$(grep -c '^[0-9]' '$mrec'); test \$n -gt 100 && test \$(grep '^[0-9]' '$mrec' | awk -F, 'NF == 27 && \$24 != \"\" && \$27 != \"\"' | wc -l) -eq \$n"
check "mirror --record: the file reads back (replay --export-mot)" \
  "$bin" replay "$mrec" --export-mot "$tmp/mirror.mot"
check "mirror --record: drive --recording --check plays it" \
  bash -c "'$bin' drive --recording '$mrec' --check --json | jq -e '.event == \"playback_check\" and .rows > 100' > /dev/null"
"$bin" mirror --duration 0.5 --record "$mrec" > /dev/null 2> "$tmp/kept.err"
status=$?
check "mirror --record: an existing file is kept (1) unless --force" \
  bash -c "test $status -eq 1 && grep -q 'force' '$tmp/kept.err'"
"$bin" mirror --duration 0.5 --record "$mrec" --force > /dev/null 2>&1
check "mirror --record --force replaces it" test $? -eq 0

# Bad input: refused before anything moves.
{
  head -n 20 "$rec"
  grep '^[0-9]' "$rec" | sed -n 5p
} > "$tmp/back.csv"
"$bin" drive --rig "$rig" --recording "$tmp/back.csv" --check > /dev/null 2> "$tmp/back.err"
status=$?
check "a recording whose time goes back fails (1), naming file:line" \
  bash -c "test $status -eq 1 && grep -q 'back.csv:[0-9]*: t_s' '$tmp/back.err'"
"$bin" drive --rig "$rig" --recording "$tmp/none.csv" > /dev/null 2> "$tmp/none.err"
status=$?
check "a missing recording fails (1), naming it" \
  bash -c "test $status -eq 1 && grep -q none.csv '$tmp/none.err'"
"$bin" drive --rig "$rig" --recording "$rec" --isb 0 30 0 > /dev/null 2>&1
check "--recording with a target is a usage error (2)" test $? -eq 2

e2e_end
