#!/usr/bin/env bash
# End to end: a station over TLS. The test makes its own CA and a broker
# certificate signed by it (openssl, at test time), and a second CA that
# signed nothing; it starts mosquitto with a TLS listener (passwords, an
# ACL) on a free loopback port, and reads with Debian's mosquitto_sub over
# TLS as the independent client:
#  - `readout --mqtt mqtts://... --mqtt-ca CA` publishes, and every sample
#    that arrives is one of the readout's own --json lines;
#  - the wrong CA is refused: exit 1, the message names the CA file and the
#    certificate check that failed, nothing published;
#  - so is a reader of that station (--from) with the wrong CA;
#  - without --mqtt-ca the system's CAs do not know the test's CA: refused
#    the same way, saying so.
#
#   bash tests/mqtt/mqtt_tls_e2e.sh /path/to/swingspin
set -uo pipefail
# shellcheck source=tests/mqtt/e2e_lib.sh
source "$(dirname "$0")/e2e_lib.sh"
e2e_bin "$@"
# jq -e for a check: its output would hide the check's own line.
jq_quiet() { jq "$@" > /dev/null; }
e2e_start mqtt_tls_e2e
command -v openssl > /dev/null || {
  printf '%s: openssl is needed (Debian: apt-get install openssl)\n' "$prog" >&2
  exit 1
}
add_user lab labpw 'topic readwrite swingspin/lab/#'
add_user viewer viewpw 'topic read swingspin/#'

# The certificates: a CA, the broker's (for 127.0.0.1) signed by it, another CA.
make_ca() {
  openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj "/CN=$2" \
    -keyout "$tmp/$1.key" -out "$tmp/$1.pem" 2>> "$tmp/openssl.log"
}
make_ca ca 'swingspin test CA'
make_ca other 'a CA that signed nothing here'
openssl req -newkey rsa:2048 -nodes -subj '/CN=127.0.0.1' \
  -keyout "$tmp/broker.key" -out "$tmp/broker.csr" 2>> "$tmp/openssl.log"
printf 'subjectAltName=IP:127.0.0.1\n' > "$tmp/san.ext"
openssl x509 -req -days 2 -in "$tmp/broker.csr" -CA "$tmp/ca.pem" -CAkey "$tmp/ca.key" \
  -CAcreateserial -extfile "$tmp/san.ext" -out "$tmp/broker.pem" 2>> "$tmp/openssl.log"
check "openssl made the CA and the broker's certificate" \
  bash -c "openssl verify -CAfile '$tmp/ca.pem' '$tmp/broker.pem' > /dev/null"
chmod 644 "$tmp"/*.key # mosquitto reads them as its own user

start_broker "" "cafile $tmp/ca.pem
certfile $tmp/broker.pem
keyfile $tmp/broker.key"
url=mqtts://127.0.0.1:$port

stdbuf -oL mosquitto_sub -h 127.0.0.1 -p "$port" --cafile "$tmp/ca.pem" -u viewer -P viewpw \
  -V 5 -q 1 -t 'swingspin/lab/#' -v -d > "$tmp/all.out" 2>&1 &
pids+=($!)
check "mosquitto_sub subscribed over TLS" until_true grep -q 'received SUBACK' "$tmp/all.out"

"$bin" readout --json --duration 1 --mqtt "$url" --mqtt-ca "$tmp/ca.pem" --station lab \
  --mqtt-credentials "$tmp/lab.cred" > "$tmp/lines.jsonl" 2> "$tmp/readout.err"
check "readout over mqtts with --mqtt-ca exits 0" test $? -eq 0
published=$(sed -n 's/.*station lab: \([0-9]*\) samples published.*/\1/p' "$tmp/readout.err")
check "it published samples ($published)" test "${published:-0}" -gt 10
arrived() { (($(messages all swingspin/lab/sample | wc -l) == published)); }
check "every sample published arrived over TLS" until_true arrived
messages all swingspin/lab/sample > "$tmp/got.jsonl"
check "each sample is one of the readout's own --json lines" \
  jq_quiet -e -n --slurpfile got "$tmp/got.jsonl" --slurpfile lines "$tmp/lines.jsonl" \
  '($lines | map({(.t_s | tostring): .}) | add) as $by_t |
   all($got[]; del(.utc) as $g | $by_t[$g.t_s | tostring] == $g)'

before=$(messages all swingspin/lab/sample | wc -l)
"$bin" readout --json --duration 0.5 --mqtt "$url" --mqtt-ca "$tmp/other.pem" --station lab \
  --mqtt-credentials "$tmp/lab.cred" > /dev/null 2> "$tmp/wrong.err"
check "the wrong CA: exit 1" test $? -eq 1
check "the wrong CA: the message names the CA file" grep -q -- "--mqtt-ca $tmp/other.pem" "$tmp/wrong.err"
check "the wrong CA: the message says the certificate check failed" \
  grep -q 'TLS handshake failed.*certificate verify failed' "$tmp/wrong.err"

"$bin" readout --json --duration 0.5 --mqtt "$url" --mqtt-ca "$tmp/other.pem" --from lab \
  --mqtt-credentials "$tmp/viewer.cred" > /dev/null 2> "$tmp/from.err"
check "--from with the wrong CA: exit 1" test $? -eq 1
check "--from with the wrong CA: the message names the CA file" \
  grep -q -- "--from lab: --mqtt $url: the TLS handshake failed.*--mqtt-ca $tmp/other.pem" "$tmp/from.err"

"$bin" readout --json --duration 0.5 --mqtt "$url" --station lab \
  --mqtt-credentials "$tmp/lab.cred" > /dev/null 2> "$tmp/system.err"
check "no --mqtt-ca: exit 1" test $? -eq 1
check "no --mqtt-ca: the message says the system's certificates do not know it" \
  grep -q "signed by the CA in the system's certificates (or give --mqtt-ca FILE)" "$tmp/system.err"
check "nothing was published by the refused stations" \
  test "$(messages all swingspin/lab/sample | wc -l)" -eq "$before"

e2e_end
