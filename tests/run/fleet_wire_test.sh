#!/usr/bin/env bash
# Nothing readable on the wire (issue 11 §2). Two robots' belief services
# (`wpca service beliefs --share`, UDP only: shared memory is off, so local
# traffic crosses the loopback interface) exchange their belief sets while
# tcpdump captures loopback. Without --security the capture holds the
# beliefs' WP strings and the topic and partition names (the control: the
# search finds plaintext when there is some); with --security it holds none
# of them, and the exchange still completes.
# Usage: fleet_wire_test.sh path/to/wpca path/to/sharing_make_fleet_db   (DDS domains 183, 184)
set -uo pipefail
wpca=$1
make_db=$2
source "$(dirname "$0")/../support/processes.sh"

command -v tcpdump >/dev/null || { echo "FAIL: tcpdump is missing (scripts/setup.sh installs it)"; exit 1; }
"$wpca" fleet init "$tmp/pki" --name wiretest >/dev/null || { echo "FAIL: wpca fleet init"; exit 1; }
for r in alpha bravo; do "$wpca" fleet add "$tmp/pki" $r >/dev/null || { echo "FAIL: wpca fleet add $r"; exit 1; }; done

# exchange MODE DOMAIN [--security DIR]: both robots synchronised while tcpdump captured; the capture in $tmp/MODE.pcap
exchange() {
  local mode=$1 domain=$2
  shift 2
  "$make_db" alpha "$tmp/$mode-alpha.db" 50 0.3 >/dev/null && "$make_db" bravo "$tmp/$mode-bravo.db" 50 0.9 >/dev/null || {
    fail "sharing_make_fleet_db"
    return
  }
  tcpdump -i lo -U -n -w "$tmp/$mode.pcap" udp 2>"$tmp/$mode.tcpdump" &
  local capture=$!
  pids+=($capture)
  sleep 1
  local robots=()
  for r in alpha bravo; do
    "$wpca" --udp-only "$@" service beliefs --store "$tmp/$mode-$r.db" --robot-id $r --share --domain "$domain" >"$tmp/$mode-$r.log" 2>&1 &
    robots+=($!)
    pids+=($!)
  done
  local done_both=
  for _ in $(seq 600); do
    grep -q "sync: bravo synchronised" "$tmp/$mode-alpha.log" && grep -q "sync: alpha synchronised" "$tmp/$mode-bravo.log" && {
      done_both=1
      break
    }
    sleep 0.1
  done
  [[ $done_both ]] && ok "$mode: both robots synchronised" || fail "$mode: the exchange did not complete: $(tail -3 "$tmp/$mode-alpha.log")"
  for p in "${robots[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${robots[@]}"; do wait "$p" 2>/dev/null; done
  sleep 0.5
  kill -INT "$capture" 2>/dev/null
  wait "$capture" 2>/dev/null
  local size
  size=$(stat -c %s "$tmp/$mode.pcap" 2>/dev/null || echo 0)
  [[ $size -gt 20000 ]] && ok "$mode: captured $size bytes on loopback" || fail "$mode: the capture holds only $size bytes: $(cat "$tmp/$mode.tcpdump")"
}

# Plaintext that must not be seen: WP strings of the beliefs, their names, topic names.
secrets=('e{at:(' 'world_frame_image' 'camera_pose' 'wpca/belief_set_chunks' 'wpca/beliefs' 'wpca/fleet')
count_secrets() {  # count_secrets FILE: how many of the strings occur
  local n=0
  for s in "${secrets[@]}"; do grep -a -F -q -- "$s" "$1" && n=$((n + 1)); done
  echo $n
}

exchange plain 183
plain=$(count_secrets "$tmp/plain.pcap")
[[ $plain -ge 4 ]] && ok "without security, $plain of ${#secrets[@]} plaintext strings are on the wire (the search works)" ||
  fail "without security only $plain of ${#secrets[@]} plaintext strings were found: the capture missed the exchange"

exchange secure 184 --security "$tmp/pki"
for s in "${secrets[@]}"; do
  grep -a -F -q -- "$s" "$tmp/secure.pcap" && fail "with security, '$s' is readable on the wire"
done
secure=$(count_secrets "$tmp/secure.pcap")
[[ $secure -eq 0 ]] && ok "with security, none of the ${#secrets[@]} strings is on the wire"
# The partition names travel only inside the signed permissions documents of the
# authentication handshake (DDS Security sends them in plaintext by design), never with data.
for r in alpha bravo; do
  all=$(grep -a -o -F "wpca/$r" "$tmp/secure.pcap" | wc -l)
  granted=$(grep -a -o -F "<partition>wpca/$r</partition>" "$tmp/secure.pcap" | wc -l)
  [[ $all -eq $granted ]] && ok "with security, 'wpca/$r' appears only in permissions documents ($granted times)" ||
    fail "with security, 'wpca/$r' appears $all times, $granted of them in permissions documents"
done

exit $((failures > 0))
