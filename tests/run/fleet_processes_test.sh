#!/usr/bin/env bash
# Fleet sharing across processes (issue 10):
#   1. examples/fleet/run_two_robots.sh: robot bravo finds alpha's world frame
#      by image correlation (Eq. 5.6), localizes at alpha's corner and adopts
#      alpha's belief set; `wpca beliefs --source alpha` lists what it took.
#   2. Without multicast: `wpca fleet serve` and a robot that joins it with
#      --discovery-server are seen by an observer that uses the same server,
#      and not by one that uses multicast discovery.
#   1b. in a room with two corners that look alike, bravo reports the match
#      as ambiguous (exit 3) and adopts nothing.
# Usage: fleet_processes_test.sh path/to/wpca SOURCE_DIR DOMAIN_BASE   (domains base-2, base, base+1)
set -uo pipefail
wpca=$1
src=$2
domain=$3
source "$src/tests/support/processes.sh"  # tmp, pids, cleanup on exit, ok/fail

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
# `wpca beliefs --source alpha` lists exactly the beliefs the adoption added (a
# merged one keeps bravo's provenance): its count is the "N added" of the line
# "adopted the belief set of 'alpha': R received, N added, M merged, S skipped".
n_from_alpha=$(grep -o "adopted from 'alpha': [0-9]*" "$tmp/example.log" | grep -o "[0-9]*$" || echo 0)
adoption=$(grep -o "adopted the belief set of 'alpha': [0-9]* received, [0-9]* added, [0-9]* merged, [0-9]* skipped" "$tmp/example.log" | tail -1)
n_added=$(sed -E 's/.* ([0-9]+) added, .*/\1/' <<<"$adoption")
[[ -n $adoption && $n_added -gt 0 && $n_from_alpha -eq $n_added ]] && ok "wpca beliefs --source alpha lists the $n_from_alpha beliefs the adoption added ($adoption)" \
  || fail "wpca beliefs --source alpha lists $n_from_alpha beliefs; the adoption said: '${adoption:-nothing}'"
grep -q '"robot": "alpha"' "$tmp/fleet/fleet.json" && ok "wpca fleet --json listed alpha" || fail "wpca fleet --json did not list alpha"

# --- 1b. look-alike corners: ambiguous, never guessed -------------------------------
twins=(--world "$src/examples/fleet/worlds/fleet_room.wp" --world-name fleet_twins)
"$wpca" run "$src/examples/fleet/plans/find_and_map.wp" "${twins[@]}" --robot-id alpha --start 1.5,1.5,135 --seed 11 \
  --out "$tmp/twins_alpha" --domain $((domain - 2)) --serve-for 120 >"$tmp/twins_alpha.log" 2>&1 &
pids+=($!)
for _ in $(seq 600); do grep -q "serving the beliefs" "$tmp/twins_alpha.log" && break; sleep 0.1; done
"$wpca" run "$src/examples/fleet/plans/join_world_frame.wp" "${twins[@]}" --robot-id bravo --start 3,2.5,0 --seed 12 \
  --out "$tmp/twins_bravo" --domain $((domain - 2)) --join alpha >"$tmp/twins_bravo.log" 2>&1
rc=$?
[ $rc -eq 3 ] && ok "look-alike corners: exit 3" || { fail "look-alike corners: exit $rc"; tail -20 "$tmp/twins_bravo.log"; }
grep -q "world-frame match against 'alpha': ambiguous" "$tmp/twins_bravo.log" && ok "$(grep -o 'ambiguous: corners.*' "$tmp/twins_bravo.log" | tail -1)" \
  || fail "no ambiguity reported"
grep -q "adopted the belief set" "$tmp/twins_bravo.log" && fail "bravo adopted a belief set at a guessed corner" || ok "nothing adopted at a guessed corner"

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
