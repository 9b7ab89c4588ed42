# Sourced by the multi-process tests (tests/*/..._test.sh): a temporary
# folder, the processes started in the background (append their pids to
# `pids`), stopped with SIGINT then SIGKILL on exit, and ok/fail counting.
# KEEP_TMP=1 keeps the folder for a look afterwards.
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  # A process killed with -9 leaves its shared-memory segments in /dev/shm;
  # this removes those of dead processes only.
  command -v fastdds >/dev/null && fastdds shm clean >/dev/null 2>&1
  [ "${KEEP_TMP:-}" ] && echo "kept $tmp" || rm -rf "$tmp"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok: $*"; }
