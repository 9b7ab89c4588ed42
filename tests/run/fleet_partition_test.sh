#!/usr/bin/env bash
# Fleets that survive partitions (issue 11 §3). Two robots' belief services
# (`wpca service beliefs --share`), each in its own network namespace joined
# by a veth pair, UDP only (shared memory would cross the namespaces). Each
# store knows 3 planes both see and 1000 points only it knows. The link is
# slowed (tbf) so that a set takes seconds to cross, cut in the middle of an
# exchange, and restored: both report the outage and the recovery and
# resynchronise; nothing is lost (every peer point is adopted) and nothing is
# duplicated (each peer belief once; the totals are exact). Then robot alpha
# is killed with -9 and restarted with its beliefs.db: it rejoins, both
# resynchronise, and nothing changes (the adoption ledger is in the db).
# Needs root (ip netns, tc); CI runs as root. DDS domain 157.
# Usage: fleet_partition_test.sh path/to/wpca path/to/sharing_make_fleet_db
set -uo pipefail
wpca=$1
make_db=$2
source "$(dirname "$0")/../support/processes.sh"
domain=157
points=1000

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
# About 1 Mbit/s each way: a set of 400 points takes a few seconds, so the cut lands mid-exchange.
for side in "$ns_a $veth_a" "$ns_b $veth_b"; do
  set -- $side
  tc -n "$1" qdisc add dev "$2" root tbf rate 1mbit burst 16kb latency 2s || { echo "FAIL: tc tbf on $2"; exit 1; }
done

"$make_db" alpha "$tmp/alpha.db" $points 0.3 >"$tmp/alpha.count" || { echo "FAIL: sharing_make_fleet_db alpha"; exit 1; }
"$make_db" bravo "$tmp/bravo.db" $points 0.9 >"$tmp/bravo.count" || { echo "FAIL: sharing_make_fleet_db bravo"; exit 1; }
alpha_own=$(cat "$tmp/alpha.count")
bravo_own=$(cat "$tmp/bravo.count")
echo "alpha knows $alpha_own beliefs, bravo $bravo_own"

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
grep -E "sync: (alpha|bravo) (sync failed|outage|recovered|synchronised)" "$tmp/alpha.log" "$tmp/bravo.log" | sed 's/^/  /'

# What each adopted from the other, read from its beliefs.db: every peer point once.
check_store() {  # check_store ROBOT PEER: ROBOT's db holds each of PEER's beliefs once and its own
  "$wpca" beliefs --db "$tmp/$1.db" --source "$2" --json >"$tmp/$1.from.json" 2>"$tmp/err" || { fail "wpca beliefs --db $1.db: $(cat "$tmp/err")"; return; }
  python3 - "$tmp/$1.from.json" "$points" <<'PY' && ok "$1 holds each of $2's $points points exactly once" || fail "$1's adopted beliefs: $(head -c 300 "$tmp/$1.from.json")"
import json, sys
doc = json.load(open(sys.argv[1]))
points = int(sys.argv[2])
ids = [b["provenance"]["source_id"] for b in doc["beliefs"]]
assert len(ids) == len(set(ids)), f"duplicated source ids: {len(ids)} beliefs, {len(set(ids))} distinct"
adopted_points = [b for b in doc["beliefs"] if b["type"] == "BELIEF_POINT"]
assert len(adopted_points) == points, f"{len(adopted_points)} adopted points, expected {points}"
PY
}
# The services write their db as they adopt; stop them to read it whole.
stop_all() {
  for p in "$pid_alpha" "$pid_bravo"; do kill -INT "$p" 2>/dev/null; done
  for p in "$pid_alpha" "$pid_bravo"; do wait "$p" 2>/dev/null; done
}
total() {  # total ROBOT: beliefs in its db
  "$wpca" beliefs --db "$tmp/$1.db" --json 2>/dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["total_matches"])'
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
alpha_total=$(total alpha)
bravo_total=$(total bravo)
# Own beliefs, plus the peer's points; the three planes both see merge (3 of the peer's, not added).
[[ $alpha_total -eq $((alpha_own + points)) ]] && ok "alpha: $alpha_total beliefs = $alpha_own own + $points of bravo" ||
  fail "alpha holds $alpha_total beliefs, expected $alpha_own + $points"
[[ $bravo_total -eq $((bravo_own + points)) ]] && ok "bravo: $bravo_total beliefs = $bravo_own own + $points of alpha" ||
  fail "bravo holds $bravo_total beliefs, expected $bravo_own + $points"

[[ $failures -eq 0 ]] && echo "fleet partition: all checks passed" || { echo "alpha log:"; tail -30 "$tmp/alpha.log"; echo "bravo log:"; tail -30 "$tmp/bravo.log"; }
exit $((failures > 0))
