#!/usr/bin/env bash
# Fleets that survive partitions (issue 11 §3), on stores from real runs
# (issue 22). Robot alpha ran Find World Frame in the lab, robot bravo Find
# World Frame and one turn of mapping from the same start (`wpca run`, its
# beliefs.db: the same corner, so one world frame; bravo knows the room,
# alpha only the corner; both hold a 512 x 424 world-frame image). Their
# belief services (`wpca service beliefs --share`) run each in its own
# network namespace joined by a veth pair, UDP only (shared memory would
# cross the namespaces). The link is slowed (tbf, 1 Mbit/s) so that a set
# with its image takes seconds to cross, cut in the middle of an exchange,
# and restored: both report the outage and the recovery with the fleet
# layer's figures and resynchronise; nothing is lost (every landmark of the
# peer is adopted or fused into one of the robot's own) and nothing is
# duplicated (each once; the totals are exact). Then robot alpha is killed
# with -9 and restarted with its beliefs.db: it rejoins, both resynchronise,
# and nothing changes (the adoption ledger is in the db).
# Needs root (ip netns, tc); CI runs as root. DDS domain 157.
# Usage: fleet_partition_test.sh path/to/wpca SOURCE_DIR
set -uo pipefail
wpca=$1
src=$2
source "$(dirname "$0")/../support/processes.sh"
domain=157

if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null || ! command -v tc >/dev/null; then
  echo "FAIL: needs root, ip (iproute2) and tc: scripts/setup.sh installs iproute2; CI runs as root"
  exit 1
fi

ns_a=wpca-a-$$
ns_b=wpca-b-$$
veth_a=wpa$$
veth_b=wpb$$
netns_cleanup() {
  cleanup
  ip netns del "$ns_a" 2>/dev/null
  ip netns del "$ns_b" 2>/dev/null
}
trap netns_cleanup EXIT

ip netns add "$ns_a" && ip netns add "$ns_b" || { echo "FAIL: ip netns add"; exit 1; }
ip link add "$veth_a" type veth peer name "$veth_b" || { echo "FAIL: ip link add veth"; exit 1; }
ip link set "$veth_a" netns "$ns_a" && ip link set "$veth_b" netns "$ns_b"
link_up() {
  ip -n "$ns_a" link set "$veth_a" up
  ip -n "$ns_b" link set "$veth_b" up
  # DDS discovery is multicast: route it over the veth (the namespaces have no default route).
  ip -n "$ns_a" route replace 224.0.0.0/4 dev "$veth_a"
  ip -n "$ns_b" route replace 224.0.0.0/4 dev "$veth_b"
}
ip -n "$ns_a" addr add 10.213.0.1/24 dev "$veth_a"
ip -n "$ns_b" addr add 10.213.0.2/24 dev "$veth_b"
ip -n "$ns_a" link set lo up
ip -n "$ns_b" link set lo up
link_up
# About 1 Mbit/s each way: a set with its 651 kB image takes several seconds, so the cut lands mid-exchange.
for side in "$ns_a $veth_a" "$ns_b $veth_b"; do
  set -- $side
  tc -n "$1" qdisc add dev "$2" root tbf rate 1mbit burst 16kb latency 2s || { echo "FAIL: tc tbf on $2"; exit 1; }
done

# The two stores, from real runs (a few seconds each, no DDS).
run_robot() {  # run_robot ROBOT PLAN SEED
  "$wpca" run "$2" --world "$src/examples/worlds/lab.wp" --robot-id "$1" --start 1.8,2.0,0 --seed "$3" --out "$tmp/$1.run" \
    >"$tmp/$1.run.log" 2>&1 || { echo "FAIL: wpca run for $1: $(tail -3 "$tmp/$1.run.log")"; exit 1; }
  cp "$tmp/$1.run/beliefs.db" "$tmp/$1.db"
}
run_robot alpha "$src/examples/plans/find_world_frame.wp" 1
run_robot bravo "$src/examples/fleet/plans/find_and_map.wp" 2
landmarks() {  # landmarks ROBOT: the ids of its own world-frame planes, lines, points and cylinders, one per line
  "$wpca" beliefs --db "$tmp/$1.db" --json | python3 -c '
import json, sys
doc = json.load(sys.stdin)
for b in doc["matches"]:
    if b["frame"] == "FRAME_WORLD" and b["type"] in ("BELIEF_PLANE", "BELIEF_LINE", "BELIEF_POINT", "BELIEF_CYLINDER") and "provenance" not in b:
        print(b["id"])'
}
total() {  # total ROBOT: beliefs in its db
  "$wpca" beliefs --db "$tmp/$1.db" --json 2>/dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["total_matches"])'
}
landmarks alpha >"$tmp/alpha.landmarks"
landmarks bravo >"$tmp/bravo.landmarks"
alpha_own=$(total alpha)
bravo_own=$(total bravo)
echo "alpha knows $alpha_own beliefs ($(wc -l <"$tmp/alpha.landmarks") landmarks), bravo $bravo_own ($(wc -l <"$tmp/bravo.landmarks") landmarks)"
[[ $(wc -l <"$tmp/bravo.landmarks") -gt $(wc -l <"$tmp/alpha.landmarks") ]] || { echo "FAIL: bravo's mapping run knows no more than alpha's"; exit 1; }

start() {  # start ROBOT NAMESPACE: the robot's belief service, sharing, in its namespace
  ip netns exec "$2" "$wpca" --udp-only service beliefs --store "$tmp/$1.db" --robot-id "$1" --share --sync-period 30 --domain $domain \
    >>"$tmp/$1.log" 2>&1 &
  pids+=($!)
  eval "pid_$1=$!"
}
wait_for() {  # wait_for FILE PATTERN SECONDS [FROM_LINE]: the pattern appears in FILE (after line FROM_LINE)
  local from=${4:-0}
  for _ in $(seq 1 $(($3 * 10))); do
    tail -n +$((from + 1)) "$1" 2>/dev/null | grep -q -- "$2" && return 0
    sleep 0.1
  done
  return 1
}
lines() { wc -l <"$1"; }

start alpha "$ns_a"
start bravo "$ns_b"

# 1. The cut, in the middle of an exchange.
if wait_for "$tmp/alpha.log" "sync: bravo fetching" 60; then
  ok "alpha found bravo and started fetching its set"
else
  fail "alpha never started fetching from bravo: $(tail -5 "$tmp/alpha.log")"
fi
sleep 0.5
if grep -q "sync: bravo synchronised" "$tmp/alpha.log"; then
  fail "the exchange finished within 0.5 s: the link is not slow enough for a cut in the middle"
fi
mark_a=$(lines "$tmp/alpha.log")
mark_b=$(lines "$tmp/bravo.log")
ip -n "$ns_a" link set "$veth_a" down
echo "link cut at $(date +%T)"
sleep 8  # longer than the 3 s after which a peer is gone and the 5 s after which a stalled transfer fails
wait_for "$tmp/alpha.log" "sync: bravo outage" 5 "$mark_a" && ok "alpha reports bravo's outage" || fail "alpha reported no outage"
wait_for "$tmp/bravo.log" "sync: alpha outage" 5 "$mark_b" && ok "bravo reports alpha's outage" || fail "bravo reported no outage"
link_up
echo "link restored at $(date +%T)"
for pair in "alpha bravo" "bravo alpha"; do
  set -- $pair
  mark=$([[ $1 == alpha ]] && echo "$mark_a" || echo "$mark_b")
  wait_for "$tmp/$1.log" "sync: $2 recovered" 60 "$mark" && ok "$1 reports $2's recovery" || fail "$1 reported no recovery of $2"
  wait_for "$tmp/$1.log" "sync: $2 synchronised" 90 "$mark" && ok "$1 resynchronised with $2" || fail "$1 never resynchronised with $2"
done
grep -E "sync: (alpha|bravo) (sync failed|outage|recovered|synchronised)|fleet: (alpha|bravo) (gone|back)" "$tmp/alpha.log" "$tmp/bravo.log" | sed 's/^/  /'
# The sync reports the fleet layer's figures for the same outage (issue 22 §5).
for pair in "alpha bravo" "bravo alpha"; do
  set -- $pair
  fleet_back=$(grep -m1 -oE "fleet: $2 back \(after [0-9.]+ s\)" "$tmp/$1.log" | grep -oE "[0-9]+\.[0-9]+")
  sync_back=$(grep -m1 -oE "sync: $2 recovered: back after [0-9.]+ s" "$tmp/$1.log" | grep -oE "[0-9]+\.[0-9]+")
  fleet_gone=$(grep -m1 -oE "fleet: $2 gone \(silent for [0-9.]+ s\)" "$tmp/$1.log" | grep -oE "[0-9]+\.[0-9]+")
  sync_gone=$(grep -m1 -oE "sync: $2 outage: silent for [0-9.]+ s" "$tmp/$1.log" | grep -oE "[0-9]+\.[0-9]+")
  [[ -n $fleet_back && $fleet_back == "$sync_back" && -n $fleet_gone && $fleet_gone == "$sync_gone" ]] &&
    ok "$1: the sync and the fleet layer agree on $2's outage (silent for $fleet_gone s, back after $fleet_back s)" ||
    fail "$1: the fleet layer says $2 was gone after ${fleet_gone:-?} s and back after ${fleet_back:-?} s, the sync ${sync_gone:-?} s and ${sync_back:-?} s"
done
# The images crossed (a real store's world-frame image) and no set was refused for them.
grep -q "image(s) fetched" "$tmp/alpha.log" && grep -q "image(s) fetched" "$tmp/bravo.log" && ok "both fetched the other's world-frame image" ||
  fail "an image never crossed: $(grep -h 'synchronised' "$tmp/alpha.log" "$tmp/bravo.log" | head -2)"
if grep -h "sync failed" "$tmp/alpha.log" "$tmp/bravo.log" | grep -q "image"; then
  fail "a set was refused for its image: $(grep -h 'sync failed' "$tmp/alpha.log" "$tmp/bravo.log" | grep -m1 image)"
fi

# What each adopted from the other, read from its beliefs.db: each of the
# peer's landmarks once, either adopted (its own belief here, provenance
# source_id) or fused into one of this robot's (its origin `peer#id` in contributors).
check_store() {  # check_store ROBOT PEER
  "$wpca" beliefs --db "$tmp/$1.db" --json >"$tmp/$1.final.json" 2>"$tmp/err" || { fail "wpca beliefs --db $1.db: $(cat "$tmp/err")"; return; }
  python3 - "$tmp/$1.final.json" "$tmp/$2.landmarks" "$2" <<'PY' && ok "$1 holds each of $2's $(wc -l <"$tmp/$2.landmarks") landmarks exactly once" || fail "$1's adopted beliefs: see above"
import json, sys
doc = json.load(open(sys.argv[1]))
doc["beliefs"] = doc["matches"]
assert len(doc["beliefs"]) == doc["total_matches"], "the listing is not whole"
landmarks = [int(x) for x in open(sys.argv[2]).read().split()]
peer = sys.argv[3]
adopted = [b["provenance"]["source_id"] for b in doc["beliefs"] if b["source_robot"] == peer and "provenance" in b]
assert len(adopted) == len(set(adopted)), f"duplicated source ids: {len(adopted)} beliefs, {len(set(adopted))} distinct"
fused = [int(t.split("#")[1]) for b in doc["beliefs"] for t in b.get("contributors", []) if t.split("#")[0] == peer and b["source_robot"] != peer]
held = adopted + fused
missing = [l for l in landmarks if l not in held]
twice = [l for l in landmarks if held.count(l) > 1]
assert not missing, f"{len(missing)} of {peer}'s landmarks are nowhere: {missing[:10]}"
assert not twice, f"{peer}'s landmarks held more than once: {twice[:10]}"
print(f"  {len(adopted)} adopted, {len(set(fused) & set(landmarks))} fused into own beliefs")
PY
}
# The services write their db as they adopt; stop them to read it whole.
stop_all() {
  for p in "$pid_alpha" "$pid_bravo"; do kill -INT "$p" 2>/dev/null; done
  for p in "$pid_alpha" "$pid_bravo"; do wait "$p" 2>/dev/null; done
}

# 2. A restart with beliefs.db: alpha killed with -9, then started again.
mark_b=$(lines "$tmp/bravo.log")
kill -9 "$pid_alpha"
wait "$pid_alpha" 2>/dev/null
wait_for "$tmp/bravo.log" "sync: alpha outage" 10 "$mark_b" && ok "bravo reports alpha gone after kill -9" || fail "bravo did not see alpha go"
mark_a=$(lines "$tmp/alpha.log")
start alpha "$ns_a"
wait_for "$tmp/bravo.log" "sync: alpha recovered" 60 "$mark_b" && ok "bravo reports alpha back" || fail "bravo did not see alpha come back"
wait_for "$tmp/alpha.log" "sync: bravo synchronised" 90 "$mark_a" && ok "the restarted alpha resynchronised with bravo" ||
  fail "the restarted alpha never resynchronised"
after=$(tail -n +$((mark_a + 1)) "$tmp/alpha.log" | grep -m1 "sync: bravo synchronised")
echo "  $after"
[[ $after == *" 0 added"* ]] && ok "the restarted alpha added nothing: its ledger came back with beliefs.db" ||
  fail "the restarted alpha adopted again: $after"
wait_for "$tmp/bravo.log" "sync: alpha synchronised" 90 "$mark_b" && ok "bravo resynchronised with the restarted alpha" ||
  fail "bravo never resynchronised with the restarted alpha"
stop_all

check_store alpha bravo
check_store bravo alpha
"$wpca" beliefs --db "$tmp/alpha.run/beliefs.db" --json >"$tmp/alpha.before.json"
"$wpca" beliefs --db "$tmp/bravo.run/beliefs.db" --json >"$tmp/bravo.before.json"
for pair in "alpha bravo" "bravo alpha"; do
  set -- $pair
  # Its own beliefs all kept (some revised by the peer's evidence), those it
  # adopted, and the combined WPs (corners, plane pairs) it derived anew from
  # the adopted planes: nothing else.
  python3 - "$tmp/$1.before.json" "$tmp/$1.final.json" "$2" <<'PY' && ok "$1: every own belief kept; the rest adopted from $2 or derived from them" || fail "$1's totals: see above"
import json, sys
before = {b["id"]: b for b in json.load(open(sys.argv[1]))["matches"]}
after = json.load(open(sys.argv[2]))["matches"]
peer = sys.argv[3]
ids = {b["id"] for b in after}
lost = [i for i in before if i not in ids]
assert not lost, f"own beliefs lost: {lost[:10]}"
adopted = [b for b in after if b["source_robot"] == peer and "provenance" in b]
derived = [b for b in after if b["id"] not in before and not (b["source_robot"] == peer and "provenance" in b)]
odd = [(b["id"], b["type"]) for b in derived if b["type"] not in ("BELIEF_PLANE_PAIR", "BELIEF_CORNER", "BELIEF_CUBE")]
assert not odd, f"new beliefs that are neither adopted nor combined: {odd[:10]}"
assert len(after) == len(before) + len(adopted) + len(derived)
print(f"  {len(after)} beliefs = {len(before)} own + {len(adopted)} adopted from {peer} + {len(derived)} combined WPs derived from them")
PY
done

[[ $failures -eq 0 ]] && echo "fleet partition: all checks passed" || { echo "alpha log:"; tail -30 "$tmp/alpha.log"; echo "bravo log:"; tail -30 "$tmp/bravo.log"; }
exit $((failures > 0))
