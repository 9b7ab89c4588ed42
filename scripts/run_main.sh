#!/usr/bin/env bash
# The main job: `wpca run` of Find World Frame on the simulated Symmbot in the
# lab (one line per BDI cycle; the world frame found; a bird's-eye PNG, the
# beliefs and the trajectories in build/demo/run). Then compile every example
# plan file and print what each declares; render Kinect v2 frames in the lab
# and the atrium and perceive them (WPs printed, PNGs under build/demo);
# replay lab frames into the belief store over DDS and ask it, from another
# process, for its corners and walls with the Cyclone DDS example client.
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
domain=${WPCA_DOMAIN:-0}
mkdir -p build/demo
build/bin/wpca run examples/plans/find_world_frame.wp --world examples/worlds/lab.wp --start 1.6,2.6,-6 --seed 100 \
  --out build/demo/run --overwrite --domain "$domain" || status=1
echo "bird's-eye view: build/demo/run/birdseye.png"
echo
for file in $(find examples -name '*.wp' | sort); do
  build/bin/wpc "$file" || status=1
done
mkdir -p build/demo
build/bin/wpca sim examples/worlds/lab.wp --robot examples/robots/symmbot.wp --out build/demo/lab --pose 1.2,1.2,135 --pose 3.8,2.4,-135 --random 2 --seed 1
build/bin/wpca perceive build/demo/lab --png build/demo/lab/perceived
build/bin/wpca sim examples/worlds/atrium.wp --robot examples/robots/symmbot.wp --out build/demo/atrium --random 3 --seed 2
build/bin/wpca perceive build/demo/atrium --png build/demo/atrium/perceived
echo "pictures: build/demo/lab/perceived/*.png build/demo/atrium/perceived/*.png"

# Beliefs over DDS: the store answers queries until it is stopped.
rm -f build/demo/lab_beliefs.sqlite*
build/bin/wpca replay --world examples/worlds/lab.wp --robot examples/robots/symmbot.wp --seed 3 \
  --pose 1,1,-45 --pose 1,1,-20 --pose 1,1,-70 --pose 1.2,1,-100 --pose 4,1,45 --pose 4,3,135 --pose 1,3,-135 --pose 2.5,2,0 \
  --store build/demo/lab_beliefs.sqlite --domain "$domain" >build/demo/replay.log 2>&1 &
replay=$!
for _ in $(seq 600); do grep -q "frames replayed" build/demo/replay.log && break; sleep 0.1; done
cat build/demo/replay.log
build/bin/wpca_query_cyclone --domain "$domain" || status=1
build/bin/wpca query opposite_walls --domain "$domain" || status=1
kill -INT "$replay"; wait "$replay" || status=1
echo "belief store: build/demo/lab_beliefs.sqlite (build/bin/wpca replay --help, build/bin/wpca query --help)"
exit $status
