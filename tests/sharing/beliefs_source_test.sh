#!/usr/bin/env bash
# `wpca beliefs --db FILE --source PEER` on a store that adopted bob's set:
# only bob's beliefs, with their provenance (source id, revision, transform).
# Usage: beliefs_source_test.sh path/to/wpca path/to/sharing_make_adopted_db
set -uo pipefail
wpca=$1
make_db=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$make_db" "$tmp/alice.db" >"$tmp/made" || { echo "FAIL: sharing_make_adopted_db"; exit 1; }
grep -qx "2 added, 3 merged" "$tmp/made" || fail "the adoption: $(cat "$tmp/made")"

"$wpca" beliefs --db "$tmp/alice.db" --source bob >"$tmp/out" 2>"$tmp/err" || fail "wpca beliefs --db --source bob: exit $? $(cat "$tmp/err")"
cat "$tmp/out"
grep -q "beliefs of robot 'alice' adopted from 'bob': 2" "$tmp/out" || fail "the header line"
# Two PLANE rows (the east and north walls, bob's beliefs 16 and 17), revision 1, the 90° transform.
[[ $(grep -cE '^ +[0-9]+  PLANE +(16|17)  +1  ' "$tmp/out") -eq 2 ]] || fail "two adopted planes with source ids 16, 17 and revision 1"
[[ $(grep -c 't=(1.000, -2.000, 0.000) yaw=90.0deg' "$tmp/out") -eq 2 ]] || fail "the transform on both rows"
grep -q '0.05 m, 0.01 rad' "$tmp/out" || fail "the transform sigma"

# JSON: the same two, each with its provenance.
"$wpca" beliefs --db "$tmp/alice.db" --source bob --json >"$tmp/json" 2>"$tmp/err" || fail "--json: exit $?"
python3 - "$tmp/json" <<'PY' || fail "the JSON"
import json, sys
doc = json.load(open(sys.argv[1]))
assert doc["robot"] == "alice" and doc["source"] == "bob", doc
ids = sorted(b["provenance"]["source_id"] for b in doc["beliefs"])
assert ids == [16, 17], ids
for b in doc["beliefs"]:
    assert b["source_robot"] == "bob"
    assert b["provenance"]["source_revision"] == 1
    assert len(b["provenance"]["transform"]) == 16
    assert b["provenance"]["transform_sigma_m"] == 0.05
PY

# No other peer's beliefs; the whole store without --source.
"$wpca" beliefs --db "$tmp/alice.db" --source carol >"$tmp/none" 2>&1 || fail "--source carol: exit $?"
grep -q "adopted from 'carol': 0" "$tmp/none" || fail "carol: $(cat "$tmp/none")"
"$wpca" beliefs --db "$tmp/alice.db" >"$tmp/all" 2>&1 || fail "--db without --source: exit $?"
grep -q "of robot 'alice':" "$tmp/all" || fail "all: $(head -3 "$tmp/all")"
# A file that is not there: one line naming it, no file created.
"$wpca" beliefs --db "$tmp/nope.db" --source bob >"$tmp/out" 2>"$tmp/err" && fail "a missing file was accepted"
[[ -e "$tmp/nope.db" ]] && fail "a missing file was created"

if [[ $failures -ne 0 ]]; then echo "$failures failure(s)"; exit 1; fi
echo "all ok"
