#!/usr/bin/env bash
# End-to-end checks of `swingspin frames` (docs/FRAMES_CLI.md):
# the real binary, run as a user runs it, through pipes and files.
#
#   bash tests/apps/frames_e2e.sh /path/to/swingspin [/path/to/repo/examples]
#
# Prints one line per check (ok / FAIL with the reason), then a summary
# "frames_e2e: N passed, M failed". Exits 0 when every check passed, 1 when
# any failed, 2 when called wrongly. The examples directory is optional; each
# examples/essay_<subcommand>.jsonl found there must run without an error.
set -euo pipefail
# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

if (($# < 1 || $# > 2)); then
  printf 'usage: bash %s /path/to/swingspin [/path/to/examples]\n' "$0" >&2
  exit 2
fi
bin=$1
examples=${2-}
if [[ ! -x $bin ]]; then
  printf 'frames_e2e: %s is not an executable file\n' "$bin" >&2
  exit 1
fi

e2e_begin frames_e2e

# run CMD...: stdout to $tmp/out, stderr to $tmp/err, exit status in $rc.
rc=0
run() {
  rc=0
  "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
}

# Lines of a file that are not blank (spaces, tabs, CR only).
count_nonblank() { grep -c '[^[:space:]]' "$1" || true; }
count_lines() { wc -l <"$1" | tr -d ' '; }
# Output lines that carry an "error" key at the top level.
count_errors() { grep -c '^{"error"[[:space:]]*:' "$1" || true; }

good_ratio_1='{"beta": [0, 1, 0], "alpha": [1, 0, 0]}'
good_ratio_2='{"beta": [0, 2, 0], "alpha": [1, 0, 0]}'
bad_json='{"beta": [0, 1, 0], "alpha": '
bad_zero='{"beta": [0, 1, 0], "alpha": [0, 0, 0]}'

# --- help ------------------------------------------------------------------
# `frames --help` and each subcommand's --help exit 0 and describe the input.
check_help() {
  local what=$1
  shift
  local -a words=("$@")
  local -a args=(frames)
  [[ $what != frames ]] && args+=("$what")
  run "$bin" "${args[@]}" --help
  if ((rc != 0)); then
    fail "${args[*]} --help exits 0 (got $rc)"
    return
  fi
  local w
  for w in "${words[@]}"; do
    if ! grep -qF -- "$w" "$tmp/out" "$tmp/err"; then
      fail "${args[*]} --help mentions the input format ('$w' missing)"
      return
    fi
  done
  pass "${args[*]} --help exits 0 and mentions ${words[*]}"
}
check_help frames JSON '[w, x, y, z]' rotate ratio decompose solve
check_help rotate JSON '"rotation"' '"framed_vector"' '"center"'
check_help ratio JSON '"beta"' '"alpha"'
check_help decompose JSON '"rotation"' '"axis"'
check_help solve JSON '"from"' '"to"' '"axis"'

# --- usage errors exit 2 ---------------------------------------------------
check_usage() {
  local what=$1
  shift
  run "$@" </dev/null
  if ((rc == 2)); then
    pass "$what exits 2"
  else
    fail "$what exits 2 (got $rc; stderr: $(head -c 200 "$tmp/err"))"
  fi
}
check_usage "unknown subcommand (frames bogus)" "$bin" frames bogus
check_usage "missing subcommand (frames)" "$bin" frames
check_usage "unknown option (frames ratio --no-such-option)" "$bin" frames ratio --no-such-option
check_usage "unreadable FILE" "$bin" frames ratio "$tmp/does-not-exist.jsonl"

# --- a mix of good, bad and blank lines ------------------------------------
# Physical lines: 1 good, 2 bad, 3 blank, 4 good, 5 bad, 6 blank, 7 good.
printf '%s\n' "$good_ratio_1" "$bad_json" '' "$good_ratio_2" "$bad_zero" $' \t ' "$good_ratio_1" \
  >"$tmp/mixed.jsonl"
run "$bin" frames ratio <"$tmp/mixed.jsonl"
mixed_lines=$(count_lines "$tmp/out")
if ((rc == 1)); then
  pass "mixed good/bad/blank input exits 1"
else
  fail "mixed good/bad/blank input exits 1 (got $rc)"
fi
if [[ $mixed_lines == 5 ]]; then
  pass "mixed input: one output line per non-blank input line (5)"
else
  fail "mixed input: 5 output lines expected, got $mixed_lines: $(cat "$tmp/out")"
fi
# Lines 2 and 4 of the output are the errors, for input lines 2 and 5.
errors_at=$(grep -n '^{"error"' "$tmp/out" | cut -d: -f1 | tr '\n' ' ' || true)
if [[ $errors_at == "2 4 " ]] &&
  sed -n 2p "$tmp/out" | grep -q '"line"[[:space:]]*:[[:space:]]*2[^0-9]' &&
  sed -n 4p "$tmp/out" | grep -q '"line"[[:space:]]*:[[:space:]]*5[^0-9]' &&
  sed -n 1p "$tmp/out" | grep -q '"tensor"' &&
  sed -n 3p "$tmp/out" | grep -q '"tensor"' &&
  sed -n 5p "$tmp/out" | grep -q '"tensor"'; then
  pass "mixed input: answers in order, errors name input lines 2 and 5"
else
  fail "mixed input: errors expected on output lines 2 and 4 (input lines 2, 5), got: $(cat "$tmp/out")"
fi

# --- all good input exits 0 ------------------------------------------------
printf '%s\n' "$good_ratio_1" "$good_ratio_2" "$good_ratio_1" >"$tmp/good.jsonl"
run "$bin" frames ratio <"$tmp/good.jsonl"
if ((rc == 0)) && [[ $(count_lines "$tmp/out") == 3 ]] && [[ $(count_errors "$tmp/out") == 0 ]]; then
  pass "all-good input exits 0 with 3 answers"
else
  fail "all-good input exits 0 with 3 answers (got exit $rc, output: $(cat "$tmp/out"))"
fi
cp "$tmp/out" "$tmp/good.stdin.out"

# --- the FILE argument -----------------------------------------------------
run "$bin" frames ratio "$tmp/good.jsonl" </dev/null
if ((rc == 0)) && cmp -s "$tmp/out" "$tmp/good.stdin.out"; then
  pass "FILE argument gives the same answers as standard input"
else
  fail "FILE argument gives the same answers as standard input (exit $rc, output: $(cat "$tmp/out"))"
fi
run "$bin" frames ratio "$tmp/mixed.jsonl" </dev/null
if ((rc == 1)) && [[ $(count_lines "$tmp/out") == 5 ]]; then
  pass "FILE with a bad line exits 1 with 5 answers"
else
  fail "FILE with a bad line exits 1 with 5 answers (exit $rc, $(count_lines "$tmp/out") lines)"
fi

# --- the essay's worked examples -------------------------------------------
for sub in rotate ratio decompose solve; do
  f=${examples:+$examples/essay_$sub.jsonl}
  if [[ -z $f || ! -f $f ]]; then
    skip "examples/essay_$sub.jsonl not present"
    continue
  fi
  want=$(count_nonblank "$f")
  run "$bin" frames "$sub" "$f" </dev/null
  got=$(count_lines "$tmp/out")
  errors=$(count_errors "$tmp/out")
  if ((rc == 0)) && [[ $got == "$want" ]] && [[ $errors == 0 ]]; then
    pass "examples/essay_$sub.jsonl: $want lines answered, exit 0"
  else
    fail "examples/essay_$sub.jsonl: exit 0 and $want answers without error expected; got exit $rc, $got lines, $errors errors: $(head -c 400 "$tmp/out")"
  fi
done

# --- flushed per line: answer each line before the next is written ---------
# Through standard input (which std::cin's tie to std::cout may flush by
# itself) and through FILE = /dev/stdin (which nothing flushes but the tool).
check_interactive() {
  local how=$1
  shift
  coproc FRAMES { exec timeout 60 "$@" 2>/dev/null; }
  local to_frames=${FRAMES[1]}
  local from_frames=${FRAMES[0]}
  # shellcheck disable=SC2153 # FRAMES_PID is set by coproc
  local frames_pid=$FRAMES_PID
  local -a requests=("$good_ratio_1" "$bad_zero" "$good_ratio_2")
  local -a expect=('"tensor"' '^{"error"' '"tensor"')
  local ok=true sent=0 i reply
  for i in 0 1 2; do
    printf '%s\n' "${requests[i]}" >&"$to_frames"
    sent=$((sent + 1))
    reply=''
    # Unflushed, the answer would never come while the input stays open:
    # 30 s is a deadline for that failure, not a time the answer may take.
    if ! IFS= read -r -t 30 reply <&"$from_frames"; then
      fail "interactive ($how): no answer to line $((i + 1)) within 30 s of writing it (not flushed per line?)"
      ok=false
      break
    fi
    if ! grep -q -- "${expect[i]}" <<<"$reply"; then
      fail "interactive ($how): answer to line $((i + 1)) should match ${expect[i]}, got: $reply"
      ok=false
    fi
  done
  exec {to_frames}>&-
  rc=0
  wait "$frames_pid" || rc=$?
  if $ok; then
    pass "interactive ($how): each of 3 lines answered before the next was written"
  fi
  if ((sent < 3)); then
    skip "interactive ($how): exit status (not all lines were sent)"
  elif ((rc == 1)); then
    pass "interactive ($how): exits 1 after a bad line once its input is closed"
  else
    fail "interactive ($how): exit 1 expected after a bad line, got $rc"
  fi
}
check_interactive "standard input" "$bin" frames ratio
check_interactive "FILE /dev/stdin" "$bin" frames ratio /dev/stdin

e2e_end
