#!/usr/bin/env bash
# Scenario 1 of fleet sharing (thesis §5.5.1; issue 10 §3): two simulated
# Symmbots, separate `wpca run` processes on one DDS domain.
#   1. Robot alpha runs Find World Frame, maps the room from its corner
#      (examples/fleet/plans/find_and_map.wp) and stays in the fleet,
#      serving its beliefs.
#   2. Robot bravo starts elsewhere with `--join alpha`: it takes alpha's
#      world-frame image (belief 11), scores every corner it finds against it
#      by the 2D correlation of Eq. 5.6, localizes in alpha's world frame at
#      the corner that matches, and adopts alpha's belief set instead of
#      building one.
#   3. The script prints what bravo adopted from alpha.
# With --secure (issue 11): the fleet is set up first (`wpca fleet init`,
# `wpca fleet add alpha`, `wpca fleet add bravo`, in OUT_DIR/pki) and every
# DDS command runs with `--security OUT_DIR/pki`: authenticated, access
# controlled (each robot writes only in its partition) and encrypted.
# Usage: examples/fleet/run_two_robots.sh [--secure] [OUT_DIR]   ($WPCA_DOMAIN picks the DDS domain)
set -euo pipefail
cd "$(dirname "$0")/../.."
secure=
if [[ ${1:-} == --secure ]]; then secure=1; shift; fi
out=${1:-build/demo/fleet}
domain=${WPCA_DOMAIN:-0}
wpca=${WPCA_BIN:-build/bin/wpca}
world=examples/fleet/worlds/fleet_room.wp  # its first world, fleet_room: four corners that look different
plan=examples/fleet/plans/find_and_map.wp
alpha_start=${ALPHA_START:-1.5,1.5,225}
bravo_start=${BRAVO_START:-4.0,3.0,80}
mkdir -p "$out"
rm -rf "$out/alpha" "$out/bravo"
security=()
if [[ $secure ]]; then
  echo "== the fleet's PKI in $out/pki: a CA, alpha, bravo (and the operator, for wpca fleet)"
  rm -rf "$out/pki"
  "$wpca" fleet init "$out/pki" --name demo
  "$wpca" fleet add "$out/pki" alpha
  "$wpca" fleet add "$out/pki" bravo
  "$wpca" fleet list "$out/pki"
  security=(--security "$out/pki")
fi

echo "== alpha: Find World Frame from ($alpha_start), then serving its beliefs to the fleet"
"$wpca" "${security[@]}" run "$plan" --world "$world" --robot-id alpha --start "$alpha_start" --seed 11 --out "$out/alpha" \
  --domain "$domain" --serve-for 600 >"$out/alpha.log" 2>&1 &
alpha=$!
trap 'kill "$alpha" 2>/dev/null || true' EXIT
# alpha is done when its run.json says so; then it is serving.
for _ in $(seq 1200); do
  grep -q "serving the beliefs" "$out/alpha.log" && break
  kill -0 "$alpha" 2>/dev/null || { cat "$out/alpha.log"; echo "alpha stopped early" >&2; exit 1; }
  sleep 0.1
done
grep -E "world frame|after [0-9]+ cycles" "$out/alpha.log" || true
"$wpca" "${security[@]}" fleet --json --wait 5 --domain "$domain" >"$out/fleet.json"
# The entries of the JSON's robots array (a grep for "robot" also counted the
# certificate's "kind": "robot" under --secure).
robots=$(python3 -c 'import json, sys; print(len(json.load(open(sys.argv[1]))["robots"]))' "$out/fleet.json" || echo "?")
echo "the fleet: $robots robot(s) live (see $out/fleet.json)"

echo
echo "== bravo: joins alpha's world frame from ($bravo_start)"
status=0
"$wpca" "${security[@]}" run examples/fleet/plans/join_world_frame.wp --world "$world" --robot-id bravo --start "$bravo_start" --seed 12 --out "$out/bravo" \
  --domain "$domain" --join alpha 2>&1 | tee "$out/bravo.log" || status=1

echo
echo "== what bravo adopted from alpha"
"$wpca" beliefs --db "$out/bravo/beliefs.db" --source alpha || status=1
kill -INT "$alpha" 2>/dev/null || true
wait "$alpha" || true
trap - EXIT
exit $status
