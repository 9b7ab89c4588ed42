#!/usr/bin/env bash
# The BDI brain across processes (issue: the BDI brain, §3):
#   1. `wpca run` (every service in one process) and the same run split over
#      five processes (`wpca service beliefs|perception|sensor|motion|executor`)
#      give the same beliefs and the same true trajectory for the same seed;
#   2. kill -9 of the perception process mid-run: the executor names it and
#      stops within a few seconds (exit 5: a service gone);
#   3. Ctrl-C mid-run (exit 130), then `wpca run --resume DIR`: the run goes
#      on from the saved beliefs and ends with the world frame found.
# Usage: brain_processes_test.sh path/to/wpca SOURCE_DIR DOMAIN_BASE
set -uo pipefail
wpca=$1
src=$2
domain=$3  # this test uses domain .. domain+3 (rule 6)
source "$src/tests/support/processes.sh"  # tmp, pids, cleanup on exit, ok/fail

program="$src/examples/plans/find_world_frame.wp"
sim=(--world "$src/examples/worlds/lab.wp" --start 1.59,2.62,-6 --seed 100)

wait_for_line() {  # FILE TEXT SECONDS
  local i
  for ((i = 0; i < $3 * 20; i++)); do
    grep -qF -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  return 1
}

# Beliefs of an export, without what legitimately differs between runs (commit times).
normalize() {
  python3 - "$1" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d.pop("last_frame", None)
print(json.dumps(d, sort_keys=True, indent=1))
PY
}

# --- 1. one process ----------------------------------------------------------------
if "$wpca" run "$program" "${sim[@]}" --out "$tmp/one" --domain "$domain" >"$tmp/one.out" 2>"$tmp/one.err"; then
  ok "wpca run: $(grep -c '^cycle' "$tmp/one.out") cycles"
else
  fail "wpca run exited $?"; cat "$tmp/one.out" "$tmp/one.err"
fi
grep -q "^world frame found" "$tmp/one.out" && ok "$(grep '^world frame found' "$tmp/one.out")" || fail "no world frame in the embedded run"
for f in beliefs.db beliefs.json trajectory_true.tum trajectory_estimated.tum birdseye.png run.json; do
  [ -s "$tmp/one/$f" ] || fail "the run left no $f"
done

# --- 1b. five processes ----------------------------------------------------------------
d2=$((domain + 1))
start_services() {  # DOMAIN PREFIX
  "$wpca" service beliefs --executor --robot "$program" --store "$tmp/$2.sqlite" --export "$tmp/$2.json" --domain "$1" >"$tmp/$2-b.out" 2>"$tmp/$2-b.err" &
  pids+=($!); bpid=$!
  "$wpca" service perception --robot "$program" --domain "$1" >"$tmp/$2-p.out" 2>"$tmp/$2-p.err" &
  pids+=($!); ppid=$!
  "$wpca" service sensor --on-actions "${sim[@]}" --robot "$program" --domain "$1" >"$tmp/$2-s.out" 2>"$tmp/$2-s.err" &
  pids+=($!); spid=$!
  "$wpca" service motion "${sim[@]}" --domain "$1" >"$tmp/$2-m.out" 2>"$tmp/$2-m.err" &
  pids+=($!); mpid=$!
  # Each says so once it runs (the executor would also wait for them).
  wait_for_line "$tmp/$2-b.err" "Ctrl-C to stop" 60 && wait_for_line "$tmp/$2-p.err" "Ctrl-C to stop" 60 &&
    wait_for_line "$tmp/$2-s.err" "Ctrl-C to stop" 60 && wait_for_line "$tmp/$2-m.err" "Ctrl-C to stop" 60 || fail "the services of $2 did not start"
}
stop_services() {
  kill -INT "$bpid" "$ppid" "$spid" "$mpid" 2>/dev/null
  wait "$bpid" "$ppid" "$spid" "$mpid" 2>/dev/null
}
start_services "$d2" five
if timeout 120 "$wpca" service executor "$program" --domain "$d2" --out "$tmp/five" >"$tmp/five-x.out" 2>"$tmp/five-x.err"; then
  ok "wpca service executor: $(grep -c '^cycle' "$tmp/five-x.out") cycles"
else
  fail "wpca service executor exited $?"; cat "$tmp/five-x.out" "$tmp/five-x.err"
fi
stop_services
if [ "$(grep -c '^cycle' "$tmp/one.out")" = "$(grep -c '^cycle' "$tmp/five-x.out")" ] &&
   diff <(grep '^cycle' "$tmp/one.out" | sed 's/ *[0-9]* beliefs.*//') <(grep '^cycle' "$tmp/five-x.out" | sed 's/ *[0-9]* beliefs.*//') >/dev/null; then
  ok "the same cycles, goals, plans, states and actions"
else
  fail "the cycles differ"; diff <(grep '^cycle' "$tmp/one.out") <(grep '^cycle' "$tmp/five-x.out")
fi
if [ -s "$tmp/five.json" ] && diff <(normalize "$tmp/one/beliefs.json") <(normalize "$tmp/five.json") >/dev/null; then
  ok "the same beliefs ($(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['beliefs']))" "$tmp/five.json"))"
else
  fail "the beliefs differ"; diff <(normalize "$tmp/one/beliefs.json") <(normalize "$tmp/five.json") | head -20
fi
# The same true trajectory: every pose after a motion (the embedded run also logs the start).
if diff <(grep -v '^#' "$tmp/one/trajectory_true.tum" | awk '$1 > 0') <(grep -v '^#' "$tmp/five/trajectory_true.tum") >/dev/null; then
  ok "the same true trajectory ($(grep -vc '^#' "$tmp/five/trajectory_true.tum") poses)"
else
  fail "the true trajectories differ"; diff <(grep -v '^#' "$tmp/one/trajectory_true.tum") <(grep -v '^#' "$tmp/five/trajectory_true.tum") | head
fi

# --- 2. a dead service ---------------------------------------------------------------------
d3=$((domain + 2))
cat >"$tmp/spin.wp" <<WP
import "$src/examples/robots/symmbot.wp";
# Look around until localized (never: nothing here adopts a world frame),
# a run long enough to kill a service in.
plan spin {
  start: take_data -> s1;
  s1:    if localized() -> done else rotate(10 deg) -> start;
}
WP
start_services "$d3" dead
"$wpca" service executor "$tmp/spin.wp" --plan spin --max-cycles 100000 --domain "$d3" >"$tmp/dead-x.out" 2>"$tmp/dead-x.err" &
xpid=$!; pids+=("$xpid")
if wait_for_line "$tmp/dead-x.out" "cycle   6" 60; then
  { kill -9 "$ppid"; wait "$ppid"; } 2>/dev/null
  killed=$(date +%s.%N)
  for ((i = 0; i < 300; i++)); do kill -0 "$xpid" 2>/dev/null || break; sleep 0.05; done
  if kill -0 "$xpid" 2>/dev/null; then
    fail "the executor still runs 15 s after perception was killed"
  else
    wait "$xpid"; status=$?
    took=$(python3 -c "import sys; print(f'{float(sys.argv[1]) - float(sys.argv[2]):.1f}')" "$(date +%s.%N)" "$killed")
    if [ "$status" -eq 5 ] && grep -q "service 'perception' of robot 'symmbot' is gone" "$tmp/dead-x.out" "$tmp/dead-x.err"; then
      ok "the executor named the dead service and stopped (exit $status) ${took} s after kill -9: $(grep -ho "service 'perception'.*" "$tmp/dead-x.out" "$tmp/dead-x.err" | head -1)"
    else
      fail "exit $status; the executor did not name perception"; tail -5 "$tmp/dead-x.out" "$tmp/dead-x.err"
    fi
  fi
else
  fail "the spin run did not reach cycle 6"; cat "$tmp/dead-x.out" "$tmp/dead-x.err"
fi
stop_services

# --- 3. Ctrl-C, then --resume ------------------------------------------------------------------
d4=$((domain + 3))
"$wpca" run "$program" "${sim[@]}" --out "$tmp/stopped" --domain "$d4" >"$tmp/stop.out" 2>"$tmp/stop.err" &
rpid=$!; pids+=("$rpid")
if wait_for_line "$tmp/stop.out" "cycle   5" 60; then
  kill -INT "$rpid"
  wait "$rpid"; status=$?
  last=$(grep '^cycle' "$tmp/stop.out" | tail -1 | awk '{print $2}')
  # Exit 130: interrupted, not finished (0 is for a program that finished).
  if [ "$status" -eq 130 ] && grep -q '"finish": "stopped"' "$tmp/stopped/run.json" && grep -q "wpca run --resume" "$tmp/stop.out"; then
    ok "Ctrl-C stopped the run cleanly after cycle $last (beliefs saved, exit 130)"
  else
    fail "Ctrl-C: exit $status"; tail -5 "$tmp/stop.out" "$tmp/stop.err"; cat "$tmp/stopped/run.json"
  fi
  if "$wpca" run --resume "$tmp/stopped" --domain "$d4" >"$tmp/resume.out" 2>"$tmp/resume.err"; then
    first=$(grep '^cycle' "$tmp/resume.out" | head -1 | awk '{print $2}')
    if [ "$first" = "$((last + 1))" ] && grep -q "^world frame found" "$tmp/resume.out"; then
      ok "resumed at cycle $first and found the world frame: $(grep '^world frame found' "$tmp/resume.out")"
    else
      fail "resume: first cycle $first (want $((last + 1)))"; cat "$tmp/resume.out"
    fi
    # The floor found before Ctrl-C is a saved belief: the resumed run does not look for it again.
    if grep -q "find_floor_plane" "$tmp/stop.out" && ! grep -q "gravity_vector" "$tmp/resume.out"; then
      ok "the resumed run kept the floor it had found (no find_floor_plane again)"
    else
      fail "the resumed run looked for the floor again"; head -3 "$tmp/resume.out"
    fi
  else
    fail "wpca run --resume exited $?"; cat "$tmp/resume.out" "$tmp/resume.err"
  fi
else
  fail "the run did not reach cycle 5"; cat "$tmp/stop.out" "$tmp/stop.err"
fi

# --- 3b. a WP motion program over DDS: every cycle completes at once (the
# pose belief's covariance, with its negative off-diagonal terms, reaches the executor)
if "$wpca" run "$src/examples/plans/drive_square.wp" --plan drive_square_by_hand --world "$src/examples/worlds/atrium.wp" --start 6,2,0 \
    --out "$tmp/square" --domain "$d4" >"$tmp/square.out" 2>&1; then
  if grep -q "^wpca run: plan done after 8 cycles" "$tmp/square.out" && ! grep -q "sending it again\|rejected" "$tmp/square.out"; then
    ok "drive_square_by_hand over DDS: 8 cycles, none resent; $(tail -1 "$tmp/square/trajectory_true.tum" | cut -c1-60)"
  else
    fail "drive_square_by_hand over DDS"; cat "$tmp/square.out"
  fi
else
  fail "wpca run drive_square.wp exited $?"; cat "$tmp/square.out"
fi

# --- 4. a malformed plan stops before anything runs ----------------------------------------------
printf 'import "%s/examples/robots/symmbot.wp";\nplan broken {\n  start: rotate(45 deg) -> nowhere;\n}\n' "$src" >"$tmp/broken.wp"
if "$wpca" run "$tmp/broken.wp" --plan broken --out "$tmp/broken-out" --domain "$d4" >"$tmp/broken.out" 2>"$tmp/broken.err"; then
  fail "a malformed plan ran"
elif grep -q "broken.wp:3:.*error" "$tmp/broken.err" && grep -q "nothing was run" "$tmp/broken.err" && [ ! -e "$tmp/broken-out" ]; then
  ok "a malformed plan: the compiler's diagnostic ($(grep -m1 'error' "$tmp/broken.err")), nothing run, no output folder"
else
  fail "a malformed plan: no diagnostic with its location"; cat "$tmp/broken.err"
fi

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
