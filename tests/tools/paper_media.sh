#!/bin/sh
# Makes the README's pictures of the paper's study (media/paper_*.png) from a finished study
# folder: its plots copied, and two `crater render` pictures of the breakage run's last
# snapshot (the bed in section, and the fragments alone).
#
# usage: tests/tools/paper_media.sh STUDY_DIR [CRATER [RUN]]
#   STUDY_DIR  a finished `crater study scenes/paper-study.yaml --vary breakage.enabled=false,true
#              --vary tamping.drop_height=2,4,6,8,10 ...` (see docs/paper-study.md)
#   CRATER     the crater binary (default: build/src/crater)
#   RUN        the breakage run's folder in STUDY_DIR (default:
#              tamping.drop_height-10_breakage.enabled-true; breakage.enabled-true for a study
#              that varies breakage.enabled alone)
# environment: MEDIA_DIR writes the pictures elsewhere (default: media/);
#              PREFIX names them PREFIX_*.png (default: paper);
#              CRATER_GL=osmesa|egl picks the OpenGL backend.
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
study=${1:?usage: tests/tools/paper_media.sh STUDY_DIR [CRATER [RUN]]}
crater=${2:-$root/build/src/crater}
run=${3:-tamping.drop_height-10_breakage.enabled-true}
media=${MEDIA_DIR:-$root/media}
prefix=${PREFIX:-paper}
broken=$study/$run
[ -f "$study/study.csv" ] || { echo "paper_media: $study holds no finished study (no study.csv)" >&2; exit 1; }
[ -f "$broken/summary.json" ] || { echo "paper_media: no finished breakage run in $broken" >&2; exit 1; }
mkdir -p "$media"

# 1. the study's figures (the peak stress per drop height when it varies the height; the impact
#    stress and the hammer's displacement at RUN's height), and the breakage run's PSD
cp "$study/plots/crater_depth.png" "$media/${prefix}_crater_depth.png"
cp "$study/plots/br.png" "$media/${prefix}_br.png"
# the impact stress figure of RUN's group (the study's groups: its runs' values but breakage's,
# numbered in the order of study.csv's rows)
group=$(python3 -c '
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
axes = [k for k in rows[0] if "." in k]  # the varied keys, in the order run folders name them
groups, mine = [], 0
for r in rows:
    g = tuple(r[k] for k in axes if k != "breakage.enabled")
    if g not in groups: groups.append(g)
    if "_".join(k + "-" + r[k] for k in axes) == sys.argv[2]: mine = groups.index(g)
print(mine)' "$study/study.csv" "$run")
cp "$study/plots/impact_stress_$group.png" "$media/${prefix}_impact_stress.png"
[ ! -f "$study/plots/peak_stress.png" ] || cp "$study/plots/peak_stress.png" "$media/${prefix}_peak_stress.png"
# the hammer's displacement at RUN's height (a study of several heights draws one per height)
displacement=$study/plots/hammer_displacement_$group.png
[ -f "$displacement" ] || displacement=$study/plots/hammer_displacement.png
cp "$displacement" "$media/${prefix}_hammer_displacement.png"
cp "$study/plots/$run/psd.png" "$media/${prefix}_psd.png"

# 2. the last snapshot, the camera on where the hammer's base ended (the last hammer_z), the
#    hammer left out to bare the crater: in section through the axis, coloured by
#    generation; then only the fragments, intact grains faint, looking down into the crater
base=$(python3 -c 'import csv, sys; print("%.3f" % [float(r["hammer_z"]) for r in csv.DictReader(open(sys.argv[1])) if float(r["hammer_z"]) > 0][-1])' "$broken/timeseries.csv")
"$crater" render "$broken" --size 960x540 --fov 9 --camera 0,8,12 --target "0,0,$base" --color generation \
  --cut on --hammer off -o "$media/${prefix}_section.png" --force
"$crater" render "$broken" --size 960x540 --fov 14 --camera 30,35,8 --target "0,0,$base" --color generation \
  --cut off --hammer off --show fragments -o "$media/${prefix}_fragments.png" --force
ls -l "$media"/"${prefix}"_*
