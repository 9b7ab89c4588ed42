#!/usr/bin/env bash
# The two-robot example of fleet sharing with DDS Security on (issue 11):
# `examples/fleet/run_two_robots.sh --secure` sets up the fleet's PKI with
# `wpca fleet init` / `add`, and both robots, the fleet observer and the
# transfer run authenticated, access-controlled and encrypted. bravo still
# finds alpha's corner by correlation and adopts alpha's belief set; the
# observer, authenticated as the fleet's operator, sees alpha with its
# certificate's expiry.
# Usage: fleet_secure_example_test.sh path/to/wpca SOURCE_DIR DOMAIN
set -uo pipefail
wpca=$1
src=$2
domain=$3
source "$(dirname "$0")/../support/processes.sh"

WPCA_DOMAIN=$domain WPCA_BIN=$wpca bash "$src/examples/fleet/run_two_robots.sh" --secure "$tmp/fleet" >"$tmp/example.log" 2>&1
rc=$?
[ $rc -eq 0 ] && ok "the two-robot example ran with --secure" || { fail "the secure example exited $rc"; tail -40 "$tmp/example.log"; }
grep -q "DDS Security on: fleet" "$tmp/fleet/alpha.log" && ok "alpha ran with DDS Security" || fail "alpha did not say DDS Security is on"
grep -q "DDS Security on: fleet" "$tmp/fleet/bravo.log" && ok "bravo ran with DDS Security" || fail "bravo did not say DDS Security is on"
grep -q "world-frame match against 'alpha': accepted" "$tmp/example.log" && ok "bravo accepted alpha's corner by correlation" \
  || fail "bravo accepted no corner: $(grep 'world-frame match against' "$tmp/example.log")"
grep -q "adopted the belief set of 'alpha'" "$tmp/example.log" && ok "bravo adopted alpha's beliefs over the secure fleet" || fail "bravo adopted nothing"
# Only alpha runs when the observer looks: one robot, though its certificate says "kind": "robot" too.
line=$(grep -m1 "^the fleet: " "$tmp/example.log")
[[ $line == "the fleet: 1 robot(s) live"* ]] && ok "the example counted 1 live robot" || fail "the example's robot count: '${line:-no line}'"
python3 - "$tmp/fleet/fleet.json" <<'PY' && ok "the operator's observer saw alpha and its certificate expiry" || fail "wpca fleet --json with --security: $(head -c 400 "$tmp/fleet/fleet.json")"
import json, sys
doc = json.load(open(sys.argv[1]))
alpha = [r for r in doc["robots"] if r["robot"] == "alpha"]
assert alpha and alpha[0]["alive"], doc
cert = alpha[0]["certificate"]
assert cert["name"] == "alpha" and not cert["revoked"] and cert["days_left"] > 300, cert
PY
exit $((failures > 0))
