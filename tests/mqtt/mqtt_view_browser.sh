#!/usr/bin/env bash
# The class page in a real browser: a broker (passwords, an ACL), `swingspin
# view` on it, two stations published by mosquitto_pub (lab1 live with a
# known pose, lab2 offline), then class_view_browser.mjs in headless
# Chromium.
#
#   bash tests/mqtt/mqtt_view_browser.sh /path/to/swingspin NODE NODE_MODULES CHROMIUM
set -uo pipefail
(($# == 4)) || {
  printf 'usage: bash %s /path/to/swingspin NODE NODE_MODULES CHROMIUM\n' "$0" >&2
  exit 2
}
bin=$1 node=$2 node_modules=$3 chromium=$4
# shellcheck source=tests/mqtt/e2e_lib.sh
source "$(dirname "$0")/e2e_lib.sh"
e2e_start mqtt_view_browser
add_user lab1 secret1 'topic readwrite swingspin/lab1/#'
add_user lab2 secret2 'topic readwrite swingspin/lab2/#'
add_user teacher teachpw 'topic read swingspin/#'
start_broker
pub() {
  local user=$1
  shift
  mosquitto_pub -h 127.0.0.1 -p "$port" -u "$user" -P "$(sed -n 2p "$tmp/$user.cred")" -V 5 -q 1 "$@"
}
web_port=$(free_port)
"$bin" view --mqtt "$url" --mqtt-credentials "$tmp/teacher.cred" --web-port "$web_port" \
  2> "$tmp/view.err" &
pids+=($!)
check "the view says where its page is" \
  until_true grep -q "the class view at http://127.0.0.1:$web_port/" "$tmp/view.err"
# lab1 at 0.01 Hz: live for 300 s after its sample (3 periods + 0.1 s).
pub lab1 -r -t swingspin/lab1/status -m '{"schema":2,"station":"lab1","state":"online","command":"readout","rate_hz":0.01}'
pub lab1 -t swingspin/lab1/sample -m '{"schema":2,"t_s":1.5,"stale":false,"q_thorax_humerus":[0.9238795325112867,0,0,0.3826834323650898],"isb":{"plane_deg":0,"elevation_deg":45,"axial_deg":0}}'
pub lab2 -r -t swingspin/lab2/status -m '{"schema":2,"station":"lab2","state":"offline"}'
if "$node" "$(dirname "$0")/class_view_browser.mjs" "http://127.0.0.1:$web_port/" "$node_modules" \
  "$chromium" > "$tmp/browser.out" 2>&1; then
  cat "$tmp/browser.out"
  pass "the class page in Chromium"
else
  fail "the class page in Chromium" "$tmp/browser.out"
  cat "$tmp/browser.out"
fi
e2e_end
