#!/usr/bin/env bash
# Wall time of the reduced study with -j 1 (one run at a time, 2 threads each on 2 cores) and
# -j 2 (two runs at a time, 1 thread each), repeated and interleaved; prints the medians and
# their ratio. Not registered with ctest: timings on shared cores are noisy. Run it on a quiet
# machine:
#   tests/bench/study_speedup.sh build/src/crater [REPEATS] [--set K=V ...]
# Every repeat uses --force on one study folder, so the settled bed is reused and only the
# runs and the gathering are timed.
set -euo pipefail
crater=${1:?usage: $0 CRATER [REPEATS] [--set K=V ...]}
repeats=${2:-3}
shift $(( $# >= 2 ? 2 : 1 ))
here=$(cd "$(dirname "$0")/../.." && pwd)
out=$(mktemp -d)
# kept when a study fails, so that its logs can be read
trap 'status=$?; if [ $status = 0 ]; then rm -rf "$out"; else echo "logs: $out/study/logs" >&2; fi' EXIT
args=("$here/scenes/study-ci.yaml" --vary tamping.drop_height=1,2 --vary breakage.enabled=true,false
      --no-render --quiet -o "$out/study" "$@")
"$crater" study "${args[@]}" -j 2 >/dev/null   # settles the bed once
t1=() t2=()
for ((k = 0; k < repeats; k++)); do
  for j in 1 2; do
    s=$(date +%s.%N)
    "$crater" study "${args[@]}" -j "$j" --force
    e=$(date +%s.%N)
    t=$(echo "$e - $s" | bc)
    if [ "$j" = 1 ]; then t1+=("$t"); else t2+=("$t"); fi
    echo "-j $j: $t s (load $(cut -d' ' -f1 /proc/loadavg))"
  done
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
m1=$(median "${t1[@]}") m2=$(median "${t2[@]}")
echo "median -j 1: $m1 s, -j 2: $m2 s, speed-up $(echo "scale=2; $m1 / $m2" | bc)x"
