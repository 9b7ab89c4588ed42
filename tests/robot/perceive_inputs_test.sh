#!/usr/bin/env bash
# `wpca perceive` on recordings a user already has (issue 9 §1): the frame
# range selects frames 0, 2, 4; a bad camera file exits 1 with one line naming
# the file and the field.
# Usage: perceive_inputs_test.sh path/to/wpca SHARED_DATA_DIR
set -uo pipefail
wpca=$1
data=${WPCA_SHARED_DATA:-$2}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

tum="$data/tum_fr1_xyz_first37"
[[ -d "$tum" ]] || { echo "FAIL: missing test data $tum (../shared/data)"; exit 1; }

"$wpca" perceive "$tum" --first 0 --count 3 --stride 2 >"$tmp/out" 2>"$tmp/err" || fail "perceive TUM exited $?: $(cat "$tmp/err")"
frames=$(grep -oE '^frame [0-9]+' "$tmp/out" | awk '{print $2}' | tr '\n' ' ')
[[ "$frames" == "0 2 4 " ]] || fail "--first 0 --count 3 --stride 2 printed frames '$frames', want '0 2 4 '"
grep -q "camera: TUM default 525/525/319.5/239.5" "$tmp/err" || fail "the default camera note is missing: $(cat "$tmp/err")"
[[ $(grep -c "camera: TUM default" "$tmp/err") -eq 1 ]] || fail "the camera note is printed more than once"
echo "ok: frames $frames"

# A camera file with fy = 0: exit 1, one line naming the file and the field.
printf 'image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [525, 0, 319.5, 0, 0, 239.5, 0, 0, 1]\n' >"$tmp/cam.yaml"
"$wpca" perceive "$tum" --count 1 --camera "$tmp/cam.yaml" >/dev/null 2>"$tmp/err"
code=$?
[[ $code -eq 1 ]] || fail "--camera with fy = 0 exited $code, want 1"
[[ $(grep -c . "$tmp/err") -eq 1 ]] || fail "--camera with fy = 0 printed $(grep -c . "$tmp/err") lines, want 1: $(cat "$tmp/err")"
grep -qF "$tmp/cam.yaml: camera_matrix.data[4] (fy) must be a nonzero number, got 0" "$tmp/err" || fail "the error does not name the file and field: $(cat "$tmp/err")"
echo "ok: bad camera -> $code: $(cat "$tmp/err")"

# A plain folder without --depth-scale, and a wrong one.
"$wpca" perceive "$data/iclnuim_livingroom_5" >/dev/null 2>"$tmp/err"
code=$?
{ [[ $code -eq 1 ]] && grep -q "needs --depth-scale" "$tmp/err"; } || fail "plain folder without --depth-scale: exit $code: $(cat "$tmp/err")"
"$wpca" perceive "$data/iclnuim_livingroom_5" --depth-scale 0.01 >/dev/null 2>"$tmp/err"
code=$?
{ [[ $code -eq 1 ]] && grep -q "is implausible" "$tmp/err"; } || fail "wrong --depth-scale: exit $code: $(cat "$tmp/err")"
# ICL-NUIM with its own intrinsics (negative fy) and scale: 5 frames.
"$wpca" perceive "$data/iclnuim_livingroom_5" --intrinsics 481.2,-480,319.5,239.5 --depth-scale 0.0002 >"$tmp/out" 2>"$tmp/err" || fail "ICL-NUIM exited $?: $(cat "$tmp/err")"
[[ $(grep -c '^frame ' "$tmp/out") -eq 5 ]] || fail "ICL-NUIM printed $(grep -c '^frame ' "$tmp/out") frames, want 5"
# Usage: a bad flag value is exit 1 with the flag named.
"$wpca" perceive "$tum" --intrinsics 1,2,3 >/dev/null 2>"$tmp/err"
code=$?
{ [[ $code -eq 1 ]] && grep -q -- "--intrinsics: intrinsics must be fx,fy,cx,cy" "$tmp/err"; } || fail "--intrinsics 1,2,3: exit $code: $(cat "$tmp/err")"

if [[ $failures -ne 0 ]]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "all perceive input cases passed"
