#!/usr/bin/env bash
# `wpca fleet list --verify` from the command line (issue 22 §5): a fresh
# fleet verifies (exit 0); after alpha's key is replaced by bravo's, plain
# `fleet list` still says "valid" (it reads fleet.json only) while --verify
# marks alpha INVALID naming members/alpha/key.pem, leaves bravo verified,
# prints a summary on stderr and exits 1; --json --verify carries "verified"
# and "problems" per member. No DDS.
# Usage: fleet_list_verify_test.sh path/to/wpca
set -uo pipefail
wpca=$1
source "$(dirname "$0")/../support/processes.sh"
pki=$tmp/pki

"$wpca" fleet init "$pki" --name clitest >/dev/null && "$wpca" fleet add "$pki" alpha >/dev/null && "$wpca" fleet add "$pki" bravo >/dev/null \
  || { echo "FAIL: wpca fleet init/add"; exit 1; }

"$wpca" fleet list "$pki" --verify >"$tmp/clean.out" 2>"$tmp/clean.err"
rc=$?
[ $rc -eq 0 ] && ok "a fresh fleet verifies (exit 0)" || fail "a fresh fleet: --verify exited $rc: $(cat "$tmp/clean.out" "$tmp/clean.err")"
n=$(grep -cE '^(operator|alpha|bravo) .* verified ' "$tmp/clean.out")
[ "$n" -eq 3 ] && ok "operator, alpha and bravo are verified" || fail "$n of 3 members verified: $(cat "$tmp/clean.out")"
grep -q "INVALID" "$tmp/clean.out" && fail "a fresh fleet shows INVALID: $(cat "$tmp/clean.out")" || ok "a fresh fleet shows no INVALID"

cp "$pki/members/bravo/key.pem" "$pki/members/alpha/key.pem"
"$wpca" fleet list "$pki" >"$tmp/plain.out" 2>&1
rc=$?
[[ $rc -eq 0 ]] && grep -qE '^alpha +robot +valid ' "$tmp/plain.out" && ok "without --verify alpha still shows valid (fleet.json only)" \
  || fail "plain fleet list (exit $rc): $(cat "$tmp/plain.out")"

"$wpca" fleet list "$pki" --verify >"$tmp/bad.out" 2>"$tmp/bad.err"
rc=$?
[ $rc -ne 0 ] && ok "--verify on a tampered folder exits nonzero ($rc)" || fail "--verify on a tampered folder exited 0"
grep -qE '^alpha +robot +INVALID ' "$tmp/bad.out" && ok "alpha is INVALID" || fail "alpha is not INVALID: $(cat "$tmp/bad.out")"
grep -q "^  INVALID: members/alpha/key.pem is not the private key of members/alpha/cert.pem" "$tmp/bad.out" \
  && ok "the problem names members/alpha/key.pem" || fail "no problem naming members/alpha/key.pem: $(cat "$tmp/bad.out")"
grep -qE '^bravo +robot +verified ' "$tmp/bad.out" && ok "bravo is still verified" || fail "bravo is not verified: $(cat "$tmp/bad.out")"
grep -q "1 of 3 member(s) fail (alpha)" "$tmp/bad.err" && ok "stderr sums it up: 1 of 3 members fail (alpha)" \
  || fail "no summary on stderr: $(cat "$tmp/bad.err")"

"$wpca" fleet list "$pki" --verify --json >"$tmp/bad.json" 2>/dev/null
rc=$?
python3 - "$tmp/bad.json" <<'PY' && [ $rc -ne 0 ] && ok "--json --verify: verified and problems per member, exit $rc" || fail "--json --verify (exit $rc): $(head -c 600 "$tmp/bad.json")"
import json, sys
doc = json.load(open(sys.argv[1]))
members = {m["name"]: m for m in doc["members"]}
assert doc["verified"] is False and doc["fleet_problems"] == [], doc
alpha, bravo = members["alpha"], members["bravo"]
assert alpha["verified"] is False and len(alpha["problems"]) == 1 and "members/alpha/key.pem" in alpha["problems"][0], alpha
assert bravo["verified"] is True and bravo["problems"] == [], bravo
assert members["operator"]["verified"] is True, members["operator"]
PY
exit $((failures > 0))
