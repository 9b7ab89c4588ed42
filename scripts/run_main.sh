#!/usr/bin/env bash
# The main job: compile every example plan file and print what each
# declares; then run the simulated Symmbot: render Kinect v2 frames in the
# lab and the atrium, and perceive them (WPs printed, PNGs under build/demo).
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
for file in $(find examples -name '*.wp' | sort); do
  build/bin/wpc "$file" || status=1
done
mkdir -p build/demo
build/bin/wpca sim examples/worlds/lab.wp --robot examples/robots/symmbot.wp --out build/demo/lab --pose 1.2,1.2,135 --pose 3.8,2.4,-135 --random 2 --seed 1
build/bin/wpca perceive build/demo/lab --png build/demo/lab/perceived
build/bin/wpca sim examples/worlds/atrium.wp --robot examples/robots/symmbot.wp --out build/demo/atrium --random 3 --seed 2
build/bin/wpca perceive build/demo/atrium --png build/demo/atrium/perceived
echo "pictures: build/demo/lab/perceived/*.png build/demo/atrium/perceived/*.png"
exit $status
