#!/usr/bin/env bash
# `wpca run` never destroys output, resumes exactly, range-checks its numbers
# and tells how it ended by its exit status (issue 19 §3-§5):
#   1. numbers: every numeric option out of range is refused with a message
#      naming it, and nothing is created (a negative --seed, a non-finite
#      --start, a start outside the world or inside a wall, implausible
#      --intrinsics of `wpca perceive`);
#   2. a run refused at start (an --out that holds a run, --plan nosuchplan,
#      a security refusal, a program without goals) creates and changes
#      nothing; --overwrite replaces a run;
#   3. exit status: 0 finished, 1 program error, 2 usage, 4 cycle limit,
#      5 service gone, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM);
#   4. --resume continues exactly: a half-done trace runs only its pending
#      commands, Find World Frame cut by --max-cycles or Ctrl-C ends with the
#      same cycles, trajectories (with their cycle numbers) and beliefs as the
#      run without a cut; a finished run is reported, world frame included,
#      and not run again.
# Usage: run_cli_test.sh path/to/wpca SOURCE_DIR DOMAIN_BASE   (domains base..base+2)
set -uo pipefail
wpca=$1
src=$2
domain=$3
source "$src/tests/support/processes.sh"  # tmp, pids, cleanup on exit, ok/fail

square="$src/examples/plans/drive_square.wp"
fwf="$src/examples/plans/find_world_frame.wp"
atrium=(--world "$src/examples/worlds/atrium.wp" --start 6,2,0 --seed 3)
lab=(--world "$src/examples/worlds/lab.wp" --start 1.59,2.62,-6 --seed 100)
d1=$domain
d2=$((domain + 1))
d3=$((domain + 2))

# expect CODE TEXT -- ARGS...: `wpca ARGS` exits CODE and prints TEXT (stdout or stderr).
expect() {
  local code=$1 text=$2
  shift 3
  "$wpca" "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [[ $got -eq $code ]] && grep -qF -- "$text" "$tmp/out" "$tmp/err"; then
    ok "wpca $* -> $got: $(grep -hF -- "$text" "$tmp/out" "$tmp/err" | head -1 | cut -c1-200)"
  else
    fail "wpca $* -> exit $got (want $code and '$text'):"; tail -n 5 "$tmp/out" "$tmp/err"
  fi
}
absent() { [[ ! -e $1 ]] && ok "nothing created at $1" || fail "$1 was created"; }
digest() { (cd "$1" && find . -type f | sort | xargs sha256sum) | sha256sum; }
unchanged() {  # DIR DIGEST WHAT
  if [[ "$(digest "$1")" == "$2" ]] && [[ ! -e "$1/.wpca-overwritten" ]]; then ok "$3: $1 unchanged"; else fail "$3: $1 changed"; ls -la "$1"; fi
}
cycles() { grep -hE '^cycle +[0-9]+ ' "$@"; }
# Beliefs of an export, without what legitimately differs between runs.
beliefs() { python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); d.pop("last_frame", None); print(json.dumps(d, sort_keys=True, indent=1))' "$1"; }
wait_for_line() {  # FILE TEXT SECONDS
  local i
  for ((i = 0; i < $3 * 20; i++)); do
    grep -qF -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  return 1
}

# --- 1. numbers ----------------------------------------------------------------------------
n="$tmp/never"
expect 2 "--seed: must be a non-negative integer" -- run "$square" --plan drive_square --seed -5 --out "$n" --domain $d1
expect 2 "--seed: must be a non-negative integer" -- run "$square" --plan drive_square --seed 18446744073709551616 --out "$n" --domain $d1
expect 2 "--seed: must be a non-negative integer" -- run "$square" --plan drive_square --seed 0x10 --out "$n" --domain $d1
expect 2 "--seed: must be a non-negative integer" -- sim "$src/examples/worlds/lab.wp" --seed -5 --out "$n"
expect 2 "--seed: must be a non-negative integer" -- replay --world "$src/examples/worlds/lab.wp" --random 1 --seed -5 --store :memory: --domain $d1
expect 2 "--max-cycles: must be an integer" -- run "$square" --plan drive_square --max-cycles -5 --out "$n" --domain $d1
expect 2 "--max-cycles: must be an integer" -- run "$square" --plan drive_square --max-cycles 0 --out "$n" --domain $d1
expect 2 "--serve-for: must be a finite number" -- run "$square" --plan drive_square --serve-for nan --out "$n" --domain $d1
expect 2 "--ack-timeout: must be a finite number" -- service executor "$square" --plan drive_square --ack-timeout inf --domain $d1
expect 1 "--start '2,2,1e308': the yaw" -- run "$square" --plan drive_square --world "$src/examples/worlds/lab.wp" --start 2,2,1e308 --out "$n" --domain $d1
expect 1 "--start '2,nan,0' must be x,y,yaw_deg" -- run "$square" --plan drive_square --start 2,nan,0 --out "$n" --domain $d1
expect 1 "is outside the world 'lab'" -- run "$square" --plan drive_square --world "$src/examples/worlds/lab.wp" --start 100,100,0 --out "$n" --domain $d1
grep -q "inside a wall" "$tmp/err" && fail "a start outside the room is called inside a wall: $(cat "$tmp/err")" || ok "outside the world is not 'inside a wall'"
expect 1 "is inside a wall or an obstacle of world 'lab'" -- run "$square" --plan drive_square --world "$src/examples/worlds/lab.wp" --start 0.05,0.05,0 --out "$n" --domain $d1
expect 1 "is outside the world 'lab'" -- service motion --world "$src/examples/worlds/lab.wp" --start -3,1,0 --domain $d1
WPCA_DOMAIN=-3 expect 1 "the DDS domain must be 0..232, got -3" -- run "$square" --plan drive_square --out "$n"
absent "$n"
# wpca perceive: --intrinsics must be plausible (|fx| <= 100 x width), before and after the images give the size.
"$wpca" sim "$src/examples/worlds/lab.wp" --out "$tmp/rec" --pose 1.2,1.2,135 --no-noise >/dev/null 2>&1 || fail "wpca sim"
depth=$(ls "$tmp"/rec/depth/*.png | head -1)
expect 1 "--intrinsics fx 1e+308 is implausible" -- perceive "$depth" --intrinsics 1e308,1e308,1e308,1e308 --depth-scale 0.001
expect 1 "fx 70000 is implausible: |fx| must be at most 100 x the width (512 px)" -- perceive "$depth" --intrinsics 70000,70000,320,240 --depth-scale 0.001
expect 1 "cx 1e+06 is implausible" -- perceive "$depth" --intrinsics 525,525,1e6,240 --depth-scale 0.001
expect 0 "planes" -- perceive "$depth" --intrinsics 525,525,319.5,239.5 --depth-scale 0.001
expect 2 "--first: must be an integer" -- perceive "$depth" --first -1 --depth-scale 0.001

# --- 2. refused at start: nothing created or changed ----------------------------------------------
w="$tmp/square"
expect 0 "plan done after 8 cycles" -- run "$square" --plan drive_square_by_hand "${atrium[@]}" --out "$w" --domain $d1
before=$(digest "$w")
expect 1 "holds a run already" -- run "$square" --plan drive_square_by_hand "${atrium[@]}" --out "$w" --domain $d1
unchanged "$w" "$before" "an --out that holds a run"
expect 1 "--plan nosuchplan: the program has no such plan" -- run "$square" --plan nosuchplan "${atrium[@]}" --out "$w" --overwrite --domain $d1
unchanged "$w" "$before" "--plan nosuchplan --overwrite"
expect 1 "--plan nosuchplan: the program has no such plan" -- run "$square" --plan nosuchplan "${atrium[@]}" --out "$tmp/new" --domain $d1
absent "$tmp/new"
expect 1 "declares no goal" -- run "$square" "${atrium[@]}" --out "$tmp/new" --domain $d1
absent "$tmp/new"
expect 2 "--resume excludes --overwrite" -- run --resume "$w" --overwrite --domain $d1
# A DDS Security refusal: member alpha may not write robot bravo's partition.
if "$wpca" fleet init "$tmp/pki" --name t >/dev/null 2>&1 && "$wpca" fleet add "$tmp/pki" alpha >/dev/null 2>&1; then
  expect 1 "access control refused member 'alpha'" -- --security "$tmp/pki" --member alpha run "$square" --plan drive_square "${atrium[@]}" --robot-id bravo --out "$tmp/new" --domain $d2
  absent "$tmp/new"
  expect 1 "access control refused member 'alpha'" -- --security "$tmp/pki" --member alpha run "$square" --plan drive_square "${atrium[@]}" --robot-id bravo --out "$w" --overwrite --domain $d2
  unchanged "$w" "$before" "a security refusal with --overwrite"
else
  fail "wpca fleet init/add"
fi
# Stopped before its first cycle (Ctrl-C while --join waits for a peer that never comes): the folder the
# run had made and its beliefs.db are removed again, and with --overwrite the old run's files come back.
interrupt_join() {  # OUT [--overwrite]
  "$wpca" run "$square" --plan drive_square "${atrium[@]}" --join nobody --out "$@" --domain $d2 >"$tmp/join.out" 2>"$tmp/join.err" &
  local jpid=$!
  pids+=("$jpid")
  if wait_for_line "$tmp/join.err" "joining 'nobody'" 60; then
    [[ -e "$1/beliefs.db" ]] && ok "while --join waits, $1/beliefs.db exists" || fail "no $1/beliefs.db while --join waits"
    kill -INT "$jpid"
    wait "$jpid"
    local rc=$?
    [[ $rc -eq 130 ]] && grep -q "interrupted while waiting; nothing was run" "$tmp/join.err" && ok "Ctrl-C before the first cycle: exit 130" \
      || { fail "Ctrl-C before the first cycle: exit $rc"; tail -n 3 "$tmp/join.err"; }
  else
    fail "--join did not start waiting"; tail -n 3 "$tmp/join.err"
  fi
}
interrupt_join "$tmp/new"
absent "$tmp/new"
interrupt_join "$w" --overwrite
unchanged "$w" "$before" "Ctrl-C before the first cycle with --overwrite"

# --overwrite replaces the run.
expect 0 "plan done after 7 cycles" -- run "$square" --plan drive_square "${atrium[@]}" --out "$w" --overwrite --domain $d1
grep -q '"plan": "drive_square"' "$w/run.json" && [[ ! -e "$w/.wpca-overwritten" ]] && [[ $(grep -c . "$w/trajectory_true.tum") -eq 9 ]] \
  && ok "--overwrite: the new run's files replaced the old ones" || fail "--overwrite: $(grep '"plan"' "$w/run.json")"

# --- 3. exit status ----------------------------------------------------------------------------
expect 4 "cycle limit reached after 3 cycles" -- run "$square" --plan drive_square "${atrium[@]}" --out "$tmp/cut" --max-cycles 3 --domain $d1
# A camera trace on the Symmbot (which has none): the compiler says so, nothing runs (issue 21 §5).
printf 'import "%s/examples/robots/symmbot.wp";\nplan scan { start: trace e{at:(0,0) m} wr Z2{range:[0, 1 m]} wr R{dir:(0,1)} with camera -> done; }\n' "$src" >"$tmp/camera.wp"
expect 1 "robot 'symmbot' has no camera" -- run "$tmp/camera.wp" --plan scan "${atrium[@]}" --out "$tmp/camera" --domain $d1
# No belief store on this domain: the executor waits for it (15 s), then names it: a service gone.
expect 5 "no belief store of robot 'symmbot' answered" -- service executor "$square" --plan drive_square --domain $d3
"$wpca" run --help >"$tmp/help" 2>&1
grep -q -- "--overwrite" "$tmp/help" && grep -q "Exit status: 0 the program finished" "$tmp/help" && grep -q "130 interrupted" "$tmp/help" \
  && ok "wpca run --help documents --overwrite and the exit status" || fail "wpca run --help: $(tail -n 3 "$tmp/help")"

# --- 4. resume exactly -------------------------------------------------------------------------------
# A half-done trace: drive_square is one transition of 7 commands; cut after 3, the resumed run runs the other 4.
expect 0 "plan done after 4 cycles (resumed after cycle 3; 7 in all)" -- run --resume "$tmp/cut" --domain $d1
[[ "$(cycles "$tmp/out" | awk '{print $2}' | tr '\n' ' ')" == "4 5 6 7 " ]] && ok "the resumed trace ran cycles 4-7" \
  || fail "the resumed trace ran cycles $(cycles "$tmp/out" | awk '{print $2}' | tr '\n' ' ')"
diff "$w/trajectory_true.tum" "$tmp/cut/trajectory_true.tum" >/dev/null && diff "$w/trajectory_estimated.tum" "$tmp/cut/trajectory_estimated.tum" >/dev/null \
  && ok "the cut square's trajectories are the uncut one's, cycles 0-7" || { fail "the cut square's trajectories differ"; diff "$w/trajectory_true.tum" "$tmp/cut/trajectory_true.tum"; }

# A run under another --robot-id resumes as that robot (its beliefs.db is that robot's).
expect 4 "cycle limit reached after 2 cycles" -- run "$square" --plan drive_square "${atrium[@]}" --robot-id delta --out "$tmp/delta" --max-cycles 2 --domain $d1
expect 0 "plan done after 5 cycles (resumed after cycle 2; 7 in all)" -- run --resume "$tmp/delta" --domain $d1
grep -q "on the simulated delta" "$tmp/err" && ok "resumed as robot delta" || fail "not resumed as delta: $(head -2 "$tmp/err")"

# Find World Frame without a cut: the reference.
"$wpca" run "$fwf" "${lab[@]}" --out "$tmp/fwf" --domain $d1 >"$tmp/fwf.out" 2>"$tmp/fwf.err"
rc=$?
frame=$(grep "^world frame found" "$tmp/fwf.out")
[[ $rc -eq 0 && -n $frame ]] && ok "Find World Frame: $(cycles "$tmp/fwf.out" | wc -l) cycles, $frame" || { fail "Find World Frame exited $rc"; tail "$tmp/fwf.out" "$tmp/fwf.err"; }
same_as_whole() {  # DIR OUT... : cycles, trajectories and beliefs as the uncut run
  local dir=$1
  shift
  if diff <(cycles "$tmp/fwf.out") <(cycles "$@") >/dev/null; then ok "$dir: the same $(cycles "$@" | wc -l) cycles as the uncut run"; else
    fail "$dir: the cycles differ from the uncut run"; diff <(cycles "$tmp/fwf.out") <(cycles "$@") | head -20; fi
  for f in trajectory_true.tum trajectory_estimated.tum; do
    diff "$tmp/fwf/$f" "$dir/$f" >/dev/null && ok "$dir: the same $f ($(grep -vc '^#' "$dir/$f") rows)" || { fail "$dir: $f differs"; diff "$tmp/fwf/$f" "$dir/$f" | head; }
  done
  diff <(beliefs "$tmp/fwf/beliefs.json") <(beliefs "$dir/beliefs.json") >/dev/null && ok "$dir: the same beliefs" || fail "$dir: the beliefs differ"
}
# Cut by --max-cycles: after find_world_frame's first take_data (its next state reads that percept), and
# after the take_data that shows the corner (the store keeps that candidate in memory only: the run goes
# on to the cycle that adopts it, then pauses).
first=$(cycles "$tmp/fwf.out" | grep -m1 "find_world_frame / start .*take_data" | awk '{print $2}')
corner=$(cycles "$tmp/fwf.out" | grep -B1 "adopt_world_frame" | grep "corner in view" | awk '{print $2}')
[[ -n $first && -n $corner ]] && ok "cuts after cycle $first (find_world_frame's first frame) and $corner (the corner in view)" \
  || fail "no find_world_frame take_data / corner in the uncut run"
for k in $first $corner; do
  "$wpca" run "$fwf" "${lab[@]}" --out "$tmp/fwf$k" --max-cycles $k --domain $d1 >"$tmp/fwf$k.out" 2>"$tmp/fwf$k.err"
  rc=$?
  ran=$(cycles "$tmp/fwf$k.out" | wc -l)
  [[ $rc -eq 4 ]] && ok "--max-cycles $k: exit 4 after $ran cycles" || fail "--max-cycles $k: exit $rc"
  if [[ $k == "$corner" ]]; then
    [[ $ran -eq $((k + 1)) ]] && grep -q "pausing after the cycle that adopts or drops the world-frame candidate" "$tmp/fwf$k.err" \
      && ok "a cut with the corner in view waited for its adoption (cycle $ran)" || fail "a cut with the corner in view stopped after $ran cycles"
  fi
  timeout 120 "$wpca" run --resume "$tmp/fwf$k" --domain $d1 >"$tmp/fwf$k.res" 2>"$tmp/fwf$k.reserr"
  rc=$?
  [[ $rc -eq 0 ]] && grep -qF "$frame" "$tmp/fwf$k.res" && ok "--resume after --max-cycles $k: exit 0, the same world frame" \
    || { fail "--resume after --max-cycles $k: exit $rc"; tail -n 5 "$tmp/fwf$k.res" "$tmp/fwf$k.reserr"; }
  same_as_whole "$tmp/fwf$k" "$tmp/fwf$k.out" "$tmp/fwf$k.res"
done
# Cut by Ctrl-C: exit 130, then the same run.
"$wpca" run "$fwf" "${lab[@]}" --out "$tmp/int" --domain $d1 >"$tmp/int.out" 2>"$tmp/int.err" &
rpid=$!
pids+=("$rpid")
if wait_for_line "$tmp/int.out" "cycle   5" 60; then
  kill -INT "$rpid"
  wait "$rpid"
  rc=$?
  [[ $rc -eq 130 ]] && grep -q '"finish": "stopped"' "$tmp/int/run.json" && ok "Ctrl-C: exit 130 after cycle $(cycles "$tmp/int.out" | tail -1 | awk '{print $2}')" \
    || { fail "Ctrl-C: exit $rc"; tail -n 3 "$tmp/int.out"; }
  timeout 120 "$wpca" run --resume "$tmp/int" --domain $d1 >"$tmp/int.res" 2>"$tmp/int.reserr"
  rc=$?
  [[ $rc -eq 0 ]] && ok "--resume after Ctrl-C: exit 0" || { fail "--resume after Ctrl-C: exit $rc"; tail -n 5 "$tmp/int.res" "$tmp/int.reserr"; }
  same_as_whole "$tmp/int" "$tmp/int.out" "$tmp/int.res"
else
  fail "the run did not reach cycle 5"; tail "$tmp/int.out" "$tmp/int.err"
fi
# SIGTERM: the same clean stop (beliefs and run.json saved), exit 143 (128 + SIGTERM).
"$wpca" run "$fwf" "${lab[@]}" --out "$tmp/term" --domain $d1 >"$tmp/term.out" 2>"$tmp/term.err" &
rpid=$!
pids+=("$rpid")
if wait_for_line "$tmp/term.out" "cycle   3" 60; then
  kill -TERM "$rpid"
  wait "$rpid"
  rc=$?
  [[ $rc -eq 143 ]] && grep -q '"finish": "stopped"' "$tmp/term/run.json" && grep -q "wpca run --resume" "$tmp/term.out" \
    && ok "SIGTERM: exit 143, stopped cleanly (run.json saved)" || { fail "SIGTERM: exit $rc"; tail -n 3 "$tmp/term.out"; }
else
  fail "the run did not reach cycle 3"; tail "$tmp/term.out" "$tmp/term.err"
fi
# A finished run: reported with its world frame, not run again, nothing changed.
before=$(digest "$tmp/fwf")
expect 0 "holds a finished run (terminated after $(cycles "$tmp/fwf.out" | wc -l) cycles" -- run --resume "$tmp/fwf" --domain $d1
grep -qF "$frame" "$tmp/out" && ok "the finished run's world frame: $(grep '^world frame' "$tmp/out")" || fail "the finished run's world frame: $(grep '^world frame' "$tmp/out")"
[[ -z "$(cycles "$tmp/out")" ]] && ok "the finished run ran no cycle" || fail "the finished run ran again: $(cycles "$tmp/out" | head -3)"
unchanged "$tmp/fwf" "$before" "--resume of a finished run"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
