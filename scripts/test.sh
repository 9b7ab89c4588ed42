#!/usr/bin/env bash
# Every test: unit, golden, round-trip (ctest), then the libFuzzer front-end
# target built with clang and run for a bounded time.
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_SECONDS=${WPCA_FUZZ_SECONDS:-60}

echo "== ctest"
ctest --test-dir build --output-on-failure -j2

echo "== fuzz (libFuzzer, ${FUZZ_SECONDS} s)"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DWPCA_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j2 --target wplang_fuzz
corpus=build-fuzz/corpus
mkdir -p "$corpus"
find tests/wplang/golden examples -name '*.wp' -exec cp {} "$corpus/" \;
# Fails (nonzero exit) on any crash, timeout, leak or sanitizer report. Seeded (house rule 6).
build-fuzz/tests/fuzz/wplang_fuzz -seed=20161213 -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
  -max_len=4096 -print_final_stats=1 -artifact_prefix=build-fuzz/ "$corpus" 2>&1 | tail -n 25
echo "fuzz: no crash, hang, leak or sanitizer report in ${FUZZ_SECONDS} s"
