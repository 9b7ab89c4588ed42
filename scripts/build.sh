#!/usr/bin/env bash
# Configures and builds WPCA in ./build (Ninja, -j2, ccache).
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="$PWD"  # share the cache between clones of the repository
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j2
