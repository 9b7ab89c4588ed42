#!/usr/bin/env bash
# `wpca` on bad input: exit 1 with one line naming the file and field, exit 2
# on usage errors, never an abort (134) or a segfault (139).
# Usage: wpca_cli_test.sh path/to/wpca SOURCE_DIR
set -uo pipefail
wpca=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

# expect CODE TEXT -- ARGS...: exit status CODE, stderr one line containing TEXT.
expect() {
  local code=$1 text=$2
  shift 3
  "$wpca" "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  local lines
  lines=$(grep -c . "$tmp/err")
  # Compiler diagnostics of a .wp file come as `file:line:col: error: ...`
  # with the source line and a caret under it (3 lines); anything else is one line.
  local want_lines=1
  if head -n 1 "$tmp/err" | grep -qE '\.wp:[0-9]+:[0-9]+: error: '; then want_lines=3; fi
  if [[ $got -ne $code ]] || ! grep -qF -- "$text" "$tmp/err" || { [[ $code -eq 1 ]] && [[ $lines -ne $want_lines ]]; }; then
    echo "FAIL: wpca $* -> exit $got (want $code), stderr:"
    cat "$tmp/err"
    echo "  (wanted one line containing: $text)"
    failures=$((failures + 1))
  else
    echo "ok: wpca $* -> $got: $(head -c 200 "$tmp/err")"
  fi
}

# A good recording to spoil.
"$wpca" sim "$src/examples/worlds/lab.wp" --out "$tmp/rec" --pose 1.2,1.2,135 --no-noise >/dev/null 2>&1 || { echo "FAIL: wpca sim"; exit 1; }
"$wpca" perceive "$tmp/rec" >/dev/null || { echo "FAIL: wpca perceive on a good recording"; exit 1; }

# The ground issue's case: "timestamp": "x" (exit 134 before).
cp -r "$tmp/rec" "$tmp/ts"
sed -i 's/"timestamp": [0-9.e+-]*/"timestamp": "x"/' "$tmp/ts/frames.json"
expect 1 "$tmp/ts/frames.json: frames[0].timestamp must be a number, got \"x\"" -- perceive "$tmp/ts"

cp -r "$tmp/rec" "$tmp/fmt"
sed -i 's/"wpca-recording-1"/"wpca-recording-9"/' "$tmp/fmt/frames.json"
expect 1 "$tmp/fmt/frames.json: format must be \"wpca-recording-1\"" -- perceive "$tmp/fmt"

cp -r "$tmp/rec" "$tmp/json"
printf '{"format": "wpca-recording-1", "frames": [' >"$tmp/json/frames.json"
expect 1 "$tmp/json/frames.json: not a WPCA recording: invalid JSON" -- perceive "$tmp/json"

cp -r "$tmp/rec" "$tmp/png"
printf 'garbage' >"$tmp/png/depth/000000.png"
expect 1 "$tmp/png/depth/000000.png: not a PNG file" -- perceive "$tmp/png"

mkdir -p "$tmp/empty"
expect 1 "no frames.json (a WPCA recording) or depth.txt" -- perceive "$tmp/empty"

# Robot file whose pose refers to itself (a segfault before).
printf 'robot r {\n  sensor k : depth { mount: r.k.mount; }\n}\nbelief camera_pose : POSE = r.k.mount;\n' >"$tmp/cyclic.wp"
expect 1 "cyclic.wp:2:29: error: pose reference cycle: r.k.mount -> r.k.mount" -- sim "$src/examples/worlds/lab.wp" --robot "$tmp/cyclic.wp" --out "$tmp/never"

# World with a bad value.
printf 'world w {\n  room r { corners: [(0,0), (4,0), (4,4), (0,4)] m; height: -2 m; }\n}\n' >"$tmp/bad_world.wp"
expect 1 "$tmp/bad_world.wp:2:" -- sim "$tmp/bad_world.wp" --out "$tmp/never"

# Usage errors: exit 2.
expect 2 "" -- perceive "$tmp/rec" --subsample quarter
expect 2 "" -- sim "$src/examples/worlds/lab.wp" --pose 1,nan,0 --out "$tmp/never"
expect 2 "" -- sim "$src/examples/worlds/lab.wp" --random 5000000 --out "$tmp/never"
expect 2 "" -- frobnicate

# The thesis ratio runs (§3.7.1: every 3rd point).
"$wpca" perceive "$tmp/rec" --segmenter ransac --subsample thesis >"$tmp/thesis.txt" || { echo "FAIL: --subsample thesis"; failures=$((failures + 1)); }
grep -q "planes" "$tmp/thesis.txt" || { echo "FAIL: --subsample thesis printed no planes line"; failures=$((failures + 1)); }

if [[ $failures -ne 0 ]]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "all wpca CLI cases passed"
