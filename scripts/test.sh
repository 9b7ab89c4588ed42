#!/usr/bin/env bash
# Every test: unit, golden, round-trip (ctest), then the libFuzzer targets
# (WP front end, recordings, worlds, robot poses, DDS samples from peers)
# built with clang and run with a fixed seed for WPCA_FUZZ_SECONDS in all
# (default 180): half for the WP front end, an eighth for each of the others.
#   scripts/test.sh        everything
#   scripts/test.sh fuzz   only the fuzz phase (build-fuzz)
# WPCA_BUILD_JOBS (default 2) is the fuzz build's -j.
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_SECONDS=${WPCA_FUZZ_SECONDS:-180}
JOBS=${WPCA_BUILD_JOBS:-2}
phase=${1:-all}

# Real data made by others (../shared/data beside the repository, see its
# README.md). A clone made elsewhere (git clone . /tmp/x) finds it beside the
# repository it was cloned from; $WPCA_SHARED_DATA overrides both.
if [[ -z ${WPCA_SHARED_DATA:-} && ! -d ../shared/data ]]; then
  origin=$(git config --get remote.origin.url 2>/dev/null || true)
  if [[ -n $origin && -d $origin/../shared/data ]]; then
    export WPCA_SHARED_DATA=$(cd "$origin/../shared/data" && pwd)
    echo "test data: $WPCA_SHARED_DATA (beside the repository this was cloned from)"
  fi
fi

if [[ $phase != fuzz ]]; then
  echo "== ctest"
  ctest --test-dir build --output-on-failure -j2
fi

echo "== fuzz (libFuzzer, ${FUZZ_SECONDS} s over 5 targets)"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DWPCA_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j"$JOBS" --target wplang_fuzz recording_fuzz world_fuzz robot_fuzz wire_fuzz
# Seed corpora in the build tree: WP files for the front end, worlds and robots;
# small generated recordings (plus one real TUM depth PNG) for the recording reader;
# for the front end also deep nesting, long chains and extreme numbers (generated,
# up to 1 MiB each), and the golden cases' `# expr:` lines as expressions.
data=${WPCA_SHARED_DATA:-../shared/data}
for target in wplang world robot recording wire; do rm -rf "build-fuzz/corpus/$target"; mkdir -p "build-fuzz/corpus/$target"; done
find tests/wplang/golden examples -name '*.wp' -exec cp {} build-fuzz/corpus/wplang/ \;
cp examples/worlds/*.wp build-fuzz/corpus/world/
cp examples/robots/*.wp build-fuzz/corpus/robot/
find tests/wplang/golden -name '*.wp' \( -path '*decls*' -o -name '*robot*' -o -name '*world*' \) -exec cp {} build-fuzz/corpus/robot/ \;
find tests/wplang/golden -name '*.wp' -print0 | xargs -0 python3 tests/fuzz/make_wplang_seeds.py build-fuzz/corpus/wplang
python3 tests/fuzz/make_recording_seeds.py build-fuzz/corpus/recording "$data/tum_fr1_xyz_first37"
wp_seconds=$(( FUZZ_SECONDS / 2 > 0 ? FUZZ_SECONDS / 2 : 1 ))
other_seconds=$(( FUZZ_SECONDS / 8 > 0 ? FUZZ_SECONDS / 8 : 1 ))
# Fails (nonzero exit) on any crash, timeout, leak or sanitizer report. Seeded (house rule 6).
# Extra arguments go to libFuzzer (the WP dictionary).
run_fuzz() {
  local target=$1 seconds=$2 max_len=$3
  shift 3
  echo "-- ${target}_fuzz (${seconds} s)"
  "build-fuzz/tests/fuzz/${target}_fuzz" -seed=20161213 -max_total_time="$seconds" -timeout="${FUZZ_TIMEOUT:-10}" -rss_limit_mb=2048 \
    -max_len="$max_len" -print_final_stats=1 -artifact_prefix="build-fuzz/${target}-" "$@" "build-fuzz/corpus/$target" 2>&1 | tail -n 12
}
# Inputs grow to 64 KiB (the CI run used 4 KiB before the ground issue).
# The generated deep seeds (the regression cases of the ground issue: 30,000
# `not`s, long chains, deep trees, big counts; up to 1 MiB) each run once,
# through the instrumented front end and every back end their bytes select.
# They stay out of the mutation corpus: mutating megabyte inputs would cut the
# fuzzer from ~900 to ~40 inputs/s.
rm -rf build-fuzz/deep && mkdir -p build-fuzz/deep
find build-fuzz/corpus/wplang -name 'deep_*' -exec mv {} build-fuzz/deep/ \;
echo "-- wplang_fuzz on the $(ls build-fuzz/deep | wc -l) generated deep seeds, each once"
find build-fuzz/deep -name 'deep_*' -print0 | xargs -0 build-fuzz/tests/fuzz/wplang_fuzz -timeout=60 -rss_limit_mb=2048 \
  -artifact_prefix=build-fuzz/wplang-deep- 2>&1 | tail -n 3
FUZZ_TIMEOUT=30 run_fuzz wplang "$wp_seconds" 65536 -dict=tests/fuzz/wp.dict
run_fuzz world "$other_seconds" 4096
run_fuzz robot "$other_seconds" 4096
run_fuzz recording "$other_seconds" 200000
run_fuzz wire "$other_seconds" 16384
echo "fuzz: no crash, hang, leak or sanitizer report in ${FUZZ_SECONDS} s"
