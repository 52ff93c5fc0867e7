#!/usr/bin/env bash
# One bed split over MPI ranks against one process: crater bench on the same bed, in turns.
# See tests/bench/README.md ("One bed over ranks"). Run with --help for the options.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)

particles=1000000
steps=100
relax=30
repeats=3
crater="$repo/build/src/crater"
workdir="$repo/out/split-bench"

usage() {
  cat <<EOF
usage: tests/bench/split_bench.sh [--particles N] [--steps S] [--relax R] [--repeats K]
                                  [--crater PATH] [--workdir DIR]

Times crater bench on a bed of about N grains (tiled from the shipped bench bed by
tile_bed.py, made once in WORKDIR) three ways, in turns, K times each: one process on one
thread, one process on two threads, and two MPI ranks of one thread each
(mpirun -np 2 --bind-to core). Prints every run's particle-steps per second, the medians,
and for the split runs what each rank held and spent in messages (the JSON line's rank_*
fields; the last split run's line is kept as WORKDIR/split.json).

  --particles N   grains (default $particles)
  --steps S       timed steps a run (default $steps)
  --relax R       untimed steps before (default $relax)
  --repeats K     runs of each kind (default $repeats)
  --crater PATH   the crater binary (default build/src/crater; built with MPI)
  --workdir DIR   where the tiled bed and the logs go (default out/split-bench)

Run it on a machine doing nothing else: the ratios mean nothing beside other work.
EOF
}

while [ $# -gt 0 ]; do
  case "$1" in
    --particles) particles=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --relax) relax=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    --crater) crater=$2; shift 2 ;;
    --workdir) workdir=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "split_bench.sh: unknown option '$1' (--help)" >&2; exit 2 ;;
  esac
done

mkdir -p "$workdir"
bed="$workdir/bed-$particles.csv"
opts_file="$workdir/bed-$particles.opts"
if [ ! -s "$opts_file" ]; then
  python3 "$here/tile_bed.py" "$particles" "$bed.tmp" > "$opts_file.tmp"
  mv "$bed.tmp" "$bed" && mv "$opts_file.tmp" "$opts_file"
fi
# tile_bed.py prints the options (with its own output path) and a comment
read -r -a bed_opts < <(sed -e 's/#.*//' -e "s|--packing [^ ]*|--packing $bed|" "$opts_file")
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"

json_field() { python3 -c 'import json,sys; print(json.loads(sys.stdin.read().splitlines()[-1])[sys.argv[1]])' "$1"; }
median() { python3 -c 'import statistics,sys; print("%.4g" % statistics.median(float(x) for x in sys.argv[1:]))' "$@"; }

one1=() one2=() split2=()
for k in $(seq 1 "$repeats"); do
  for kind in one1 one2 split2; do
    log="$workdir/$kind-$k.log"
    common=(bench --quiet --steps "$steps" --relax "$relax" "${bed_opts[@]}")
    case $kind in
      one1) "$crater" "${common[@]}" --threads 1 > "$log" ;;
      one2) "$crater" "${common[@]}" --threads 2 > "$log" ;;
      split2) mpirun -np 2 --bind-to core "$crater" "${common[@]}" --threads 1 > "$log"
              tail -n 1 "$log" > "$workdir/split.json" ;;
    esac
    rate=$(json_field particle_steps_per_s < "$log")
    eval "$kind+=(\"$rate\")"
    printf '%-7s run %d: %s particle-steps/s\n' "$kind" "$k" "$rate"
  done
done
m1=$(median "${one1[@]}") m2=$(median "${one2[@]}") ms=$(median "${split2[@]}")
echo "medians: one process 1 thread $m1, 2 threads $m2, 2 ranks x 1 thread $ms particle-steps/s"
python3 - "$m1" "$m2" "$ms" <<'EOF'
import sys
m1, m2, ms = map(float, sys.argv[1:])
print("2 ranks / 1 thread: %.2f; 2 ranks / 2 threads: %.2f; 2 threads / 1 thread: %.2f" % (ms / m1, ms / m2, m2 / m1))
EOF
grep -h "rank [0-9]*:" "$workdir/split2-$repeats.log"
