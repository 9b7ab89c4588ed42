#!/usr/bin/env bash
# The query clients against a belief store, over DDS on this machine.
#
#   clients_test.sh FASTDDS_CLIENT CYCLONE_CLIENT
#
# Environment:
#   WPCA_TEST_DOMAIN  the DDS domain of this test (CMake passes 91); every
#                     process gets it, so parallel tests never meet
#   STORE_CMD         the store to start, "{domain}" replaced by the domain
#                     (CMake: `wpca replay` of simulated lab frames)
#   STORE_READY       a line the store prints once its beliefs are in
#                     (CMake: "frames replayed"); the clients ask after it
#
# Checks: both clients print the corners and the wall (and the same table);
# a syntax error exits 1 with the store's message; no store exits 2 within
# the timeout; the store stops cleanly on SIGINT.
set -uo pipefail

fastdds_client=$1
cyclone_client=$2
domain=${WPCA_TEST_DOMAIN:-91}
store_cmd=${STORE_CMD:?STORE_CMD must name the store to start}
store_ready=${STORE_READY:-}
store_cmd=${store_cmd//\{domain\}/$domain}

work=$(mktemp -d)
store_pid=""
failures=0
cleanup() {
  if [ -n "$store_pid" ] && kill -0 "$store_pid" 2>/dev/null; then kill -INT "$store_pid"; wait "$store_pid"; fi
  rm -rf "$work"
}
trap cleanup EXIT

fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
expect_in() {  # FILE PATTERN WHAT
  grep -qF -- "$2" "$1" || { fail "$3: no '$2' in"; sed 's/^/    /' "$1"; }
}

# --- no store: exit 2 within the timeout, with the message ------------------
for client in "$fastdds_client" "$cyclone_client"; do
  name=$(basename "$client")
  start_ms=$(($(date +%s%N) / 1000000))
  "$client" --domain "$domain" --timeout 2 >"$work/none.out" 2>"$work/none.err"
  rc=$?
  elapsed_ms=$(($(date +%s%N) / 1000000 - start_ms))
  [ "$rc" -eq 2 ] || fail "$name without a store: exit $rc, expected 2"
  expect_in "$work/none.err" "no belief store answered on domain $domain within 2 s" "$name without a store"
  [ "$elapsed_ms" -lt 6000 ] || fail "$name without a store took ${elapsed_ms} ms (timeout 2 s)"
done

# --- start the store ---------------------------------------------------------
echo "store: $store_cmd"
$store_cmd >"$work/store.out" 2>&1 &
store_pid=$!
if [ -n "$store_ready" ]; then
  for _ in $(seq 600); do grep -qF -- "$store_ready" "$work/store.out" && break; sleep 0.1; done
  grep -qF -- "$store_ready" "$work/store.out" || { fail "the store never printed '$store_ready'"; cat "$work/store.out"; }
fi

# --- both clients: the corners and the wall ----------------------------------
for client in "$fastdds_client" "$cyclone_client"; do
  name=$(basename "$client")
  "$client" --domain "$domain" >"$work/$name.out" 2>"$work/$name.err"
  rc=$?
  [ "$rc" -eq 0 ] || { fail "$name: exit $rc, expected 0"; cat "$work/$name.err"; }
  expect_in "$work/$name.out" "query: e wr [R x R] wr Z3" "$name"
  expect_in "$work/$name.out" "query: e wr R2 where normal perp gravity" "$name"
  expect_in "$work/$name.out" "WORLD_FRAME" "$name"
  expect_in "$work/$name.out" "CORNER" "$name"
  expect_in "$work/$name.out" "e wr [R x R] wr Z3" "$name"
  expect_in "$work/$name.out" "PLANE" "$name"
  expect_in "$work/$name.out" "wr R2{" "$name"
done
# The two clients print the same table (the C twin follows the C++ one).
diff -u "$work/$(basename "$fastdds_client").out" "$work/$(basename "$cyclone_client").out" \
  || fail "the Fast DDS and Cyclone clients print different output"

# --- an error reply: exit 1 with the code and the message ----------------------
for client in "$fastdds_client" "$cyclone_client"; do
  name=$(basename "$client")
  "$client" --domain "$domain" "(((" >"$work/err.out" 2>&1
  rc=$?
  [ "$rc" -eq 1 ] || fail "$name on '(((': exit $rc, expected 1"
  expect_in "$work/err.out" "error: QUERY_SYNTAX: " "$name on '((('"
done

# --- usage: exit 2 ---------------------------------------------------------------
for client in "$fastdds_client" "$cyclone_client"; do
  "$client" --domain nine >/dev/null 2>&1
  rc=$?
  [ "$rc" -eq 2 ] || fail "$(basename "$client") --domain nine: exit $rc, expected 2"
done

# --- the store stops cleanly on SIGINT --------------------------------------------
kill -INT "$store_pid"
for _ in $(seq 100); do kill -0 "$store_pid" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$store_pid" 2>/dev/null; then
  fail "the store ignored SIGINT for 10 s"
  kill -KILL "$store_pid"
fi
wait "$store_pid"
rc=$?
store_pid=""
[ "$rc" -eq 0 ] || { fail "the store exited $rc after SIGINT, expected 0"; cat "$work/store.out"; }

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "clients_test: all checks passed"
