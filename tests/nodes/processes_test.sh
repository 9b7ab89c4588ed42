#!/usr/bin/env bash
# Beliefs over DDS across processes (issue: beliefs over DDS, §4):
#   1. one process (`wpca replay`) and three processes (`wpca service
#      sensor|perception|beliefs`) give the same beliefs for the same frames;
#   2. kill -9 of the belief process mid-replay: the file passes
#      PRAGMA integrity_check, a restarted store resumes with every committed
#      belief, the replay continues, and the end result equals the
#      uninterrupted run;
#   3. `wpca query` / `wpca beliefs` from another process; a malformed query
#      gets an error reply (exit 1); no store: exit 2 within the timeout.
# Usage: processes_test.sh path/to/wpca SOURCE_DIR DOMAIN_BASE
set -uo pipefail
wpca=$1
src=$2
domain=$3  # this test uses domain, domain+1 and domain+2 (rule 6)
source "$src/tests/support/processes.sh"  # tmp, pids, cleanup on exit, ok/fail

world=(--world "$src/examples/worlds/lab.wp" --seed 3
       --pose 1,1,-45 --pose 1,1,-20 --pose 1,1,-70 --pose 1.2,1,-100 --pose 4,1,45 --pose 4,3,135 --pose 1,3,-135 --pose 2.5,2,0)
robot=(--robot "$src/examples/robots/symmbot.wp")

# Beliefs of an export, without what legitimately differs between runs (commit times).
normalize() {
  python3 - "$1" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d.pop("last_frame", None)
print(json.dumps(d, sort_keys=True, indent=1))
PY
}

wait_for_line() {  # FILE TEXT SECONDS
  local i
  for ((i = 0; i < $3 * 10; i++)); do
    grep -qF -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  return 1
}

# --- 1. one process --------------------------------------------------------
if "$wpca" replay "${world[@]}" "${robot[@]}" --store "$tmp/one.sqlite" --export "$tmp/one.json" --exit-when-done --domain "$domain" \
    >"$tmp/one.out" 2>"$tmp/one.err"; then
  ok "wpca replay (one process): $(grep -c '^frame' "$tmp/one.out") frame lines"
else
  fail "wpca replay exited $?"; cat "$tmp/one.err"
fi
grep -q "^frame 8/8: .* WPs in -> .*world frame known" "$tmp/one.out" && ok "a line per frame, world frame known" || { fail "frame lines"; cat "$tmp/one.out"; }

# --- 1b. three processes -----------------------------------------------------
d2=$((domain + 1))
"$wpca" service beliefs "${robot[@]}" --store "$tmp/three.sqlite" --export "$tmp/three.json" --domain "$d2" >"$tmp/b.out" 2>"$tmp/b.err" &
bpid=$!; pids+=("$bpid")
"$wpca" service perception "${robot[@]}" --domain "$d2" >"$tmp/p.out" 2>"$tmp/p.err" &
ppid=$!; pids+=("$ppid")
if "$wpca" service sensor "${world[@]}" "${robot[@]}" --domain "$d2" >"$tmp/s.out" 2>"$tmp/s.err"; then
  ok "wpca service sensor: $(grep -c 'sent' "$tmp/s.out") frames sent and acknowledged"
else
  fail "wpca service sensor exited $?"; cat "$tmp/s.err"
fi

# --- 3. clients against the running store (three-process run) ---------------
if "$wpca" query 'e wr [R x R] wr Z3' --domain "$d2" >"$tmp/q.out" 2>"$tmp/q.err"; then
  grep -q "CORNER" "$tmp/q.out" && ok "wpca query corners: $(head -1 "$tmp/q.out")" || { fail "no corner in the reply"; cat "$tmp/q.out"; }
else
  fail "wpca query corners exited $?"; cat "$tmp/q.err"
fi
"$wpca" query 'e wr R2 wr (((' --domain "$d2" >"$tmp/bad.out" 2>"$tmp/bad.err"
code=$?
[[ $code -eq 1 ]] && grep -q "QUERY_SYNTAX" "$tmp/bad.err" && grep -q "error:" "$tmp/bad.err" \
  && ok "malformed query -> exit 1: $(head -1 "$tmp/bad.err")" || { fail "malformed query -> $code"; cat "$tmp/bad.err"; }
"$wpca" beliefs --json --domain "$d2" >"$tmp/all.json" 2>"$tmp/all.err" \
  && python3 -c "import json,sys; d=json.load(open('$tmp/all.json')); assert d['total_matches'] >= 12, d['total_matches']; assert 'error' not in d and 'error_message' not in d, 'an error field without an error'" \
  && ok "wpca beliefs --json: $(python3 -c "import json; print(json.load(open('$tmp/all.json'))['total_matches'])") beliefs" \
  || { fail "wpca beliefs --json"; cat "$tmp/all.err"; }
# --json reports the store's error only when there is one (issue 21 §5).
"$wpca" query 'e wr R2 wr (((' --json --domain "$d2" >"$tmp/bad.json" 2>/dev/null
python3 -c "import json; d=json.load(open('$tmp/bad.json')); assert d['error'] == 'QUERY_SYNTAX' and d['error_message'], d" \
  && ok "wpca query --json on a malformed query: error QUERY_SYNTAX" || { fail "wpca query --json, malformed: $(head -c 300 "$tmp/bad.json")"; }
start=$(date +%s)
"$wpca" query 'e' --domain $((domain + 2)) --timeout 2 >/dev/null 2>"$tmp/none.err"
code=$?
[[ $code -eq 2 ]] && grep -q "no belief store" "$tmp/none.err" && (( $(date +%s) - start < 10 )) \
  && ok "no store -> exit 2: $(cat "$tmp/none.err")" || { fail "no store -> $code"; cat "$tmp/none.err"; }

kill -INT "$bpid" "$ppid"; wait "$bpid"; bstatus=$?; wait "$ppid"
[[ $bstatus -eq 0 ]] || fail "wpca service beliefs exited $bstatus on SIGINT"
if diff <(normalize "$tmp/one.json") <(normalize "$tmp/three.json") >"$tmp/diff13"; then
  ok "one process and three processes give the same beliefs ($(python3 -c "import json; print(len(json.load(open('$tmp/one.json'))['beliefs']))"))"
else
  fail "one-process and three-process beliefs differ:"; head -40 "$tmp/diff13"
fi

# --- 2. kill -9 mid-replay ---------------------------------------------------
d3=$((domain + 2))
"$wpca" service beliefs "${robot[@]}" --store "$tmp/crash.sqlite" --domain "$d3" >"$tmp/c1.out" 2>"$tmp/c1.err" &
bpid=$!; pids+=("$bpid")
"$wpca" service perception "${robot[@]}" --domain "$d3" >"$tmp/cp.out" 2>"$tmp/cp.err" &
ppid=$!; pids+=("$ppid")
"$wpca" service sensor "${world[@]}" "${robot[@]}" --domain "$d3" --ack-timeout 1 >"$tmp/cs.out" 2>"$tmp/cs.err" &
spid=$!; pids+=("$spid")
if wait_for_line "$tmp/c1.out" "frame 4:" 60; then
  kill -9 "$bpid"; wait "$bpid" 2>/dev/null
  # The highest frame it reported committed (resends are reported as "already committed").
  committed=$(grep -v "already committed" "$tmp/c1.out" | sed -n 's/^frame \([0-9]*\):.*/\1/p' | sort -n | tail -1)
  check=$(sqlite3 "$tmp/crash.sqlite" "PRAGMA integrity_check;" 2>&1)
  [[ $check == ok ]] && ok "after kill -9 at frame $committed: integrity_check ok" || fail "integrity_check after kill -9: $check"
  "$wpca" service beliefs "${robot[@]}" --store "$tmp/crash.sqlite" --export "$tmp/crash.json" --domain "$d3" >"$tmp/c2.out" 2>"$tmp/c2.err" &
  bpid=$!; pids+=("$bpid")
  # Printed lines come after their commit: the file holds at least as many frames.
  resumed=0
  wait_for_line "$tmp/c2.err" "at frame" 20 && resumed=$(sed -n 's/.* at frame \([0-9]*\).*/\1/p' "$tmp/c2.err" | head -1)
  (( resumed >= committed && resumed > 0 )) \
    && ok "restarted store resumes at frame $resumed (frame $committed reported before the kill)" || { fail "restart: resumed at '$resumed', frame $committed reported"; cat "$tmp/c2.err"; }
  if wait "$spid"; then ok "the replay continued to the end after the restart"; else
    fail "sensor exited $? after the restart"; cat "$tmp/cs.err"
    kill -0 "$ppid" 2>/dev/null || echo "--- the perception process is gone"
    echo "--- restarted store:"; cat "$tmp/c2.out" "$tmp/c2.err"; echo "--- perception:"; cat "$tmp/cp.out" "$tmp/cp.err"
  fi
  kill -INT "$bpid" "$ppid"; wait "$bpid"; wait "$ppid"
  if diff <(normalize "$tmp/one.json") <(normalize "$tmp/crash.json") >"$tmp/diffc"; then
    ok "killed and resumed store ends with the same beliefs as the uninterrupted run"
  else
    fail "beliefs after kill -9 and resume differ:"; head -40 "$tmp/diffc"
  fi
else
  fail "the belief process never reached frame 4"; cat "$tmp/c1.err" "$tmp/cs.err"
fi

echo "$failures failure(s)"
exit $((failures > 0))
