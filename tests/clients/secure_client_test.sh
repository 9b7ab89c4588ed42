#!/usr/bin/env bash
# An outside DDS application in a secure fleet (issue 11): the Fast DDS
# example client with `--security DIR` (the fleet's `operator` client) asks a
# store that runs with `wpca --security DIR` and gets its answer; without
# security, or with a member of another fleet, it gets no answer at all.
#   secure_client_test.sh WPCA FASTDDS_CLIENT SOURCE_DIR DOMAIN
set -uo pipefail
wpca=$1
client=$2
src=$3
domain=$4
source "$(dirname "$0")/../support/processes.sh"

"$wpca" fleet init "$tmp/pki" --name clients >/dev/null || { echo "FAIL: wpca fleet init"; exit 1; }
"$wpca" fleet add "$tmp/pki" symmbot >/dev/null || { echo "FAIL: wpca fleet add symmbot"; exit 1; }
"$wpca" fleet init "$tmp/other" --name strangers >/dev/null || { echo "FAIL: wpca fleet init other"; exit 1; }

"$wpca" --security "$tmp/pki" replay --world "$src/examples/worlds/lab.wp" --seed 3 --pose 1,1,-45 --pose 1,1,-20 --store :memory: \
  --domain "$domain" >"$tmp/store.out" 2>&1 &
pids+=($!)
for _ in $(seq 600); do grep -q "frames replayed" "$tmp/store.out" && break; sleep 0.1; done
grep -q "frames replayed" "$tmp/store.out" && ok "the secure store replayed its frames" || { fail "the secure store: $(tail -3 "$tmp/store.out")"; exit 1; }

"$client" --domain "$domain" --timeout 10 --security "$tmp/pki" >"$tmp/member.out" 2>"$tmp/member.err"
rc=$?
[[ $rc -eq 0 ]] && grep -q "CORNER" "$tmp/member.out" && ok "the client as the fleet's operator got the corners" ||
  fail "the client with --security: exit $rc $(cat "$tmp/member.err") $(head -5 "$tmp/member.out")"

"$client" --domain "$domain" --timeout 3 >"$tmp/plain.out" 2>"$tmp/plain.err"
rc=$?
[[ $rc -eq 2 ]] && grep -q "no belief store answered" "$tmp/plain.err" && ok "without security the client gets no answer" ||
  fail "the client without security: exit $rc $(cat "$tmp/plain.out")"

"$client" --domain "$domain" --timeout 3 --security "$tmp/other" >"$tmp/other.out" 2>"$tmp/other.err"
rc=$?
[[ $rc -eq 2 ]] && grep -q "no belief store answered" "$tmp/other.err" && ok "another fleet's operator gets no answer" ||
  fail "the client of another fleet: exit $rc $(cat "$tmp/other.out")"

"$client" --domain "$domain" --timeout 3 --security "$tmp/pki" --member nobody >"$tmp/nobody.out" 2>"$tmp/nobody.err"
rc=$?
[[ $rc -eq 2 ]] && grep -q "secure participant" "$tmp/nobody.err" && ok "a member the fleet does not have is an error" ||
  fail "--member nobody: exit $rc $(cat "$tmp/nobody.err")"
exit $((failures > 0))
