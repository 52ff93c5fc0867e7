#!/bin/sh
# Makes the README's pictures (media/*.png) and clip (media/demo.mp4) from scenes/demo.yaml:
# one run of the demo (about 3,500 grains, breakage on, a guided hammer, 3 blows from 10 m)
# with a snapshot at every output step, then `crater render` for each picture.
#
# usage: tests/tools/make_media.sh [CRATER] [RUN_DIR]
#   CRATER   the crater binary (default: build/src/crater)
#   RUN_DIR  where the run goes (default: out/media); an existing finished run of the same
#            resolved scene is reused, so the pictures can be redrawn without simulating
# environment: STRESS_BLOW (default 2) picks the blow whose impact the stress picture shows;
#              MEDIA_SETS adds --set overrides (for a quick preview, e.g.
#              MEDIA_SETS="--set tamping.blows=1 --set breakage.enabled=false");
#              MEDIA_DIR writes the pictures elsewhere (default: media/);
#              CRATER_GL=osmesa|egl picks the OpenGL backend.
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
crater=${1:-$root/build/src/crater}
run=${2:-$root/out/media}
media=${MEDIA_DIR:-$root/media}
scene=$root/scenes/demo.yaml
stress_blow=${STRESS_BLOW:-2}
# a snapshot at every output step (0.01 s): the stress picture can catch an impact, and
# `crater render --all` rebuilds the clip from every step
sets="--set output.snapshot_every=0.01 ${MEDIA_SETS:-}"
mkdir -p "$media"

# 1. the run (reused when RUN_DIR already holds a finished run of this very scene)
# shellcheck disable=SC2086
if [ -f "$run/summary.json" ] && "$crater" check "$scene" $sets | cmp -s - "$run/scene.yaml"; then
  echo "make_media: reusing the run in $run"
else
  # shellcheck disable=SC2086
  "$crater" run "$scene" $sets -o "$run" --no-render --force
fi

# 2. which snapshots: the last one, and the one nearest the peak hammer stress of blow
#    STRESS_BLOW (hammer_stress of timeseries.csv at the snapshot times of snapshots.pvd);
#    and where the hammer's base ended (the last hammer_z), for the close-up
picks=$(python3 - "$run" "$stress_blow" <<'EOF'
import csv, math, re, sys
run, blow = sys.argv[1], int(sys.argv[2])
# (time, output step) of each snapshot: snapshot_N.vtp is output step N, what --step takes
listed = [(float(t), int(n)) for t, n in re.findall(r'timestep="([^"]+)"[^>]*file="snapshot_(\d+)\.vtp"',
                                                    open(run + "/snapshots/snapshots.pvd").read())]
times = [t for t, _ in listed]
rows = [(float(r["t"]), int(r["blow"]), float(r["hammer_stress"]), float(r["hammer_z"]))
        for r in csv.DictReader(open(run + "/timeseries.csv"))]
best, best_stress, j = 0, -1.0, 0
for k, t in enumerate(times):
    while j + 1 < len(rows) and abs(rows[j + 1][0] - t) <= abs(rows[j][0] - t):
        j += 1
    if rows[j][1] == blow and rows[j][2] > best_stress:
        best, best_stress = listed[k][1], rows[j][2]
base = [r[3] for r in rows if math.isfinite(r[3])][-1]
print(listed[-1][1], best, "%.3f" % base)
EOF
)
# shellcheck disable=SC2086
set -- $picks
last=$1 impact=$2 base=$3
echo "make_media: last output step $last, impact of blow $stress_blow at output step $impact, hammer base at $base m"

# 3. the pictures, 960 x 540, the camera square to the cut face and a fixed field of view
#    (the fitted one leaves the bed small in a 16:9 frame)
size=960x540
view="--size $size --fov 18"
# shellcheck disable=SC2086
"$crater" render "$run" --step "$last" $view --camera 0,15,5 --color generation --cut on \
  -o "$media/crater_generation.png" --force
# shellcheck disable=SC2086
# stress: a fixed range, 0-300 kPa. The automatic one (to the 99th percentile) is set by the
# fragments, whose p = tr(sigma)/3 is large for their small volume, and leaves the intact
# grains' stress bulb black
"$crater" render "$run" --step "$impact" $view --camera 0,15,5 --color stress --range 0,3e5 --cut on \
  -o "$media/impact_stress.png" --force
# the fragments close up: intact grains faint, the camera on the crater just below the
# hammer's base
"$crater" render "$run" --step "$last" --size $size --fov 11 --target "0,0,$base" --camera 25,25,5 \
  --color generation --cut off --show fragments -o "$media/fragments.png" --force
# shellcheck disable=SC2086
# force chains at the same step of the impact: the contact network by normal force, the load
# path from the hammer's base into the bed
"$crater" render "$run" --step "$impact" $view --camera 0,15,5 --chains on --cut on \
  -o "$media/force_chains.png" --force
# shellcheck disable=SC2086
# displacement: 0-0.3 m (the automatic range is set by the few fragments thrown out of the
# crater)
"$crater" render "$run" --step "$last" $view --camera 0,15,5 --color displacement --range 0,0.3 --cut on \
  -o "$media/displacement.png" --force

# 4. the clip: every output step of the three blows, 640 x 360 at 30 frames/s
"$crater" render "$run" --all --size 640x360 --fov 18 --camera 0,15,5 --color generation --cut on \
  -o "$media/demo.mp4" --force

ls -l "$media"
