# shellcheck shell=bash
# What the MQTT end-to-end scripts share (sourced): the checks, waits on a
# state (never a fixed sleep: the bound only catches a hang), and a real
# mosquitto on a free loopback port with passwords and an ACL.
#
#   source e2e_lib.sh; e2e_start NAME; start_broker; ...; e2e_end
#
# It builds on tests/support/e2e.sh (check, wait_until, stop, e2e_end, the
# clean-up of $tmp and of the processes in pids).
#
# After start_broker: $port, $url, $tmp/NAME.cred for each user made by
# add_user NAME PASSWORD ACL-LINES (before start_broker).

# shellcheck source=../support/e2e.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/e2e.sh"

e2e_start() {
  e2e_begin "$1" mosquitto mosquitto_sub mosquitto_passwd jq python3
  # Started as root, mosquitto drops to its own user, which must read its files.
  chmod 755 "$tmp"
  : > "$tmp/acl"
}

# until CMD holds, at most 60 s of wall time (a hang guard, not a wait).
until_true() { wait_until 60 "$@"; }

# add_user NAME PASSWORD 'topic readwrite swingspin/NAME/#'...
add_user() {
  local name=$1 password=$2
  shift 2
  if [[ -f $tmp/passwords ]]; then
    mosquitto_passwd -b "$tmp/passwords" "$name" "$password"
  else
    mosquitto_passwd -b -c "$tmp/passwords" "$name" "$password"
  fi
  printf 'user %s\n' "$name" >> "$tmp/acl"
  local line
  for line in "$@"; do printf '%s\n' "$line" >> "$tmp/acl"; done
  printf '%s\n%s\n' "$name" "$password" > "$tmp/$name.cred"
}

free_port() {
  python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# start_broker [PORT [LISTENER-LINES]]: a new mosquitto on PORT (default,
# or empty: a free one), with LISTENER-LINES (e.g. a TLS listener's files)
# after its listener line; its pid in $broker_pid; returns once it accepts
# connections.
start_broker() {
  port=${1:-$(free_port)}
  cat > "$tmp/mosquitto.conf" << CONF
listener $port 127.0.0.1
${2:-}
allow_anonymous false
password_file $tmp/passwords
acl_file $tmp/acl
persistence false
CONF
  mosquitto -c "$tmp/mosquitto.conf" >> "$tmp/broker.log" 2>&1 &
  broker_pid=$!
  pids+=("$broker_pid")
  until_true broker_accepts || {
    printf '%s: the broker did not start:\n' "$prog" >&2
    cat "$tmp/broker.log" >&2
    exit 1
  }
  url=mqtt://127.0.0.1:$port
}
broker_accepts() { (exec 3<> "/dev/tcp/127.0.0.1/$port") 2> /dev/null; }

# subscribe NAME USER TOPIC: mosquitto_sub in the background, -v lines in
# $tmp/NAME.out; returns once the broker acknowledged the subscription.
subscribe() {
  local user=$2
  stdbuf -oL mosquitto_sub -h 127.0.0.1 -p "$port" -u "$user" -P "$(sed -n 2p "$tmp/$user.cred")" \
    -V 5 -q 1 -t "$3" -v -d > "$tmp/$1.out" 2>&1 &
  pids+=($!)
  until_true grep -q 'received SUBACK' "$tmp/$1.out" 2> /dev/null
}
# Lines of messages (not the -d debug lines) on TOPIC in NAME.out.
messages() { grep "^$2 " "$tmp/$1.out" | cut -d' ' -f2-; }
