# What the end-to-end scripts share (sourced, not run):
#
#   source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"
#   e2e_bin_repo "$@"          # the usual two arguments (else usage, exit 2): $bin, $repo
#   e2e_begin NAME [TOOL...]   # NAME for the summary; each TOOL must be on PATH
#   ...checks...
#   e2e_end                    # "NAME: N passed, M failed"; exits 0 when none failed
#
# e2e_begin makes a temporary folder $tmp and, at exit, stops every process
# whose pid the script put in the array `pids` (SIGTERM, a bounded wait,
# then SIGKILL), runs the function e2e_cleanup when the script defines one,
# and removes $tmp. SIGTERM and SIGINT end the script (status 1) through the
# same clean-up.
#
# The checks print one line each: "ok   NAME", "FAIL NAME" (with the first
# lines of a file when given), "skip NAME".
#   pass NAME | fail NAME [FILE] | skip NAME
#   check NAME COMMAND...      pass when the command succeeds, else fail
#   wait_until SECONDS COMMAND...
#       until the command succeeds: synchronises on a state (a file's
#       contents, a port that answers), SECONDS only bounds a hang
#   stop PID                   SIGTERM, up to 5 s to go, then SIGKILL
#   near A B TOLERANCE         |A - B| <= TOLERANCE (decimal numbers)

e2e_bin_repo() {
  if (($# != 2)); then
    printf 'usage: bash %s /path/to/swingspin /path/to/repo\n' "$0" >&2
    exit 2
  fi
  bin=$1
  repo=$2
}

# The usage check of a script that takes the binary alone: sets $bin.
e2e_bin() {
  if (($# != 1)); then
    printf 'usage: bash %s /path/to/swingspin\n' "$0" >&2
    exit 2
  fi
  bin=$1
}

e2e_begin() {
  prog=$1
  shift
  local tool
  for tool in "$@"; do
    command -v "$tool" > /dev/null || {
      printf '%s: %s is needed (Debian: apt-get install %s)\n' "$prog" "$tool" "$tool" >&2
      exit 1
    }
  done
  tmp=$(mktemp -d)
  pids=()
  passed=0
  failed=0
  trap e2e_exit EXIT
  trap 'exit 1' TERM INT
}

e2e_exit() {
  local p
  for p in "${pids[@]}"; do
    stop "$p"
  done
  if declare -F e2e_cleanup > /dev/null; then
    e2e_cleanup
  fi
  rm -rf "$tmp"
}

e2e_end() {
  printf '%s: %d passed, %d failed\n' "$prog" "$passed" "$failed"
  ((failed == 0))
  exit
}

pass() {
  passed=$((passed + 1))
  printf 'ok   %s\n' "$1"
}

fail() {
  failed=$((failed + 1))
  printf 'FAIL %s\n' "$1"
  if [[ -n ${2-} && -r $2 ]]; then
    sed 's/^/    /' "$2" | head -n 8
  fi
}

skip() {
  printf 'skip %s\n' "$1"
}

check() {
  local name=$1
  shift
  if "$@"; then pass "$name"; else fail "$name"; fi
}

wait_until() {
  local secs=$1 i
  shift
  for ((i = 0; i < secs * 20; ++i)); do
    "$@" && return 0
    sleep 0.05
  done
  return 1
}

stop() {
  local i
  kill -TERM "$1" 2> /dev/null || return 0
  for ((i = 0; i < 50; ++i)); do
    kill -0 "$1" 2> /dev/null || break
    sleep 0.1
  done
  kill -KILL "$1" 2> /dev/null
  wait "$1" 2> /dev/null
  return 0
}

near() {
  awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }'
}
