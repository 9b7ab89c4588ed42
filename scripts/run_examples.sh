#!/usr/bin/env bash
# The main job (until the robot runs): compile every example plan file and
# print what each declares.
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
for file in $(find examples -name '*.wp' | sort); do
  build/bin/wpc "$file" || status=1
done
exit $status
