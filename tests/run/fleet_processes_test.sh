#!/usr/bin/env bash
# Fleet sharing across processes (issue 10):
#   1. examples/fleet/run_two_robots.sh: robot bravo finds alpha's world frame
#      by image correlation (Eq. 5.6), localizes at alpha's corner and adopts
#      alpha's belief set; `wpca beliefs --source alpha` lists what it took.
#   2. Without multicast: `wpca fleet serve` and a robot that joins it with
#      --discovery-server are seen by an observer that uses the same server,
#      and not by one that uses multicast discovery.
# Usage: fleet_processes_test.sh path/to/wpca SOURCE_DIR DOMAIN_BASE   (domains base, base+1)
set -uo pipefail
wpca=$1
src=$2
domain=$3
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  [ "${KEEP_TMP:-}" ] && echo "kept $tmp" || rm -rf "$tmp"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok: $*"; }

# --- 1. scenario 1, the example -------------------------------------------------
WPCA_DOMAIN=$domain WPCA_BIN=$wpca bash "$src/examples/fleet/run_two_robots.sh" "$tmp/fleet" >"$tmp/example.log" 2>&1
rc=$?
[ $rc -eq 0 ] && ok "the two-robot example ran" || { fail "the two-robot example exited $rc"; tail -40 "$tmp/example.log"; }
grep -q "world-frame match against 'alpha': accepted" "$tmp/example.log" && ok "bravo accepted a corner by correlation" \
  || fail "bravo accepted no corner: $(grep 'world-frame match against' "$tmp/example.log")"
grep -q "adopted the belief set of 'alpha'" "$tmp/example.log" && ok "bravo adopted alpha's beliefs" || fail "bravo adopted nothing"
# bravo's world frame is alpha's corner: both runs report the same true corner.
a_corner=$(grep -o "the true room corner ([0-9.-]*, [0-9.-]*)" "$tmp/fleet/alpha.log" | head -1)
b_corner=$(grep -o "the true room corner ([0-9.-]*, [0-9.-]*)" "$tmp/fleet/bravo.log" | head -1)
[ -n "$a_corner" ] && [ "$a_corner" = "$b_corner" ] && ok "both robots' world frames are at $a_corner" \
  || fail "alpha: '$a_corner', bravo: '$b_corner'"
n_from_alpha=$(grep -o "adopted from 'alpha': [0-9]*" "$tmp/example.log" | grep -o "[0-9]*$" || echo 0)
[ "$n_from_alpha" -ge 3 ] && ok "wpca beliefs --source alpha lists $n_from_alpha beliefs" || fail "wpca beliefs --source alpha lists $n_from_alpha beliefs"
grep -q '"robot": "alpha"' "$tmp/fleet/fleet.json" && ok "wpca fleet --json listed alpha" || fail "wpca fleet --json did not list alpha"

# --- 2. the Discovery Server ------------------------------------------------------------
ds=127.0.0.1:11968
"$wpca" fleet serve --listen $ds --duration 120 >"$tmp/ds.log" 2>&1 &
pids+=($!)
"$wpca" run "$src/examples/plans/find_world_frame.wp" --world "$src/examples/worlds/lab.wp" --start 1.6,2.6,-6 --seed 100 \
  --robot-id charlie --out "$tmp/charlie" --domain $((domain + 1)) --discovery-server $ds --serve-for 60 >"$tmp/charlie.log" 2>&1 &
pids+=($!)
seen=0
for _ in $(seq 30); do
  "$wpca" fleet --json --wait 2 --domain $((domain + 1)) --discovery-server $ds >"$tmp/ds.json" 2>/dev/null
  grep -q '"robot": "charlie"' "$tmp/ds.json" && { seen=1; break; }
done
[ $seen -eq 1 ] && ok "an observer through the Discovery Server sees charlie" || { fail "charlie not seen through the Discovery Server"; cat "$tmp/charlie.log" | tail -5; }
"$wpca" fleet --json --wait 3 --domain $((domain + 1)) >"$tmp/mc.json" 2>/dev/null
grep -q '"robot": "charlie"' "$tmp/mc.json" && fail "a multicast observer saw a Discovery Server client" || ok "a multicast observer does not see charlie"
grep -q "participant(s) registered" "$tmp/ds.log" && ok "the server logged its clients" || fail "the server logged no client"

# --- bad input ---------------------------------------------------------------------------
"$wpca" fleet --json --discovery-server 10.0.0:99999 >"$tmp/bad.log" 2>&1
rc=$?
[ $rc -ne 0 ] && grep -q "discovery-server" "$tmp/bad.log" && ok "a bad --discovery-server is refused: $(head -1 "$tmp/bad.log")" \
  || fail "a bad --discovery-server gave exit $rc: $(cat "$tmp/bad.log")"

echo "$failures failure(s)"
[ $failures -eq 0 ]
