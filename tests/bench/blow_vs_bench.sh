#!/usr/bin/env bash
# Engine speed during a blow against the bed benchmark, interleaved on this machine (issue 3:
# a blow must not run slower per particle-step than `crater bench` by more than 15 %).
# See tests/bench/README.md. Run with --help for the options.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)

crater="$repo/build/src/crater"
scene="$repo/scenes/paper.yaml"
beds="$repo/out/beds"
rounds=3
threads=2
blow_time=0.3
bench_steps=0
workdir="$repo/out/blow-vs-bench"
concurrent=0
bench_particles=20000 # crater bench's own bed, by default

usage() {
  cat <<EOF
usage: tests/bench/blow_vs_bench.sh [--rounds K] [--threads T] [--blow-time S]
                                    [--bench-steps N] [--bench-particles N] [--scene FILE]
                                    [--beds DIR] [--crater PATH] [--workdir DIR] [--concurrent]

Alternates, K times, the first S seconds of blow 1 of SCENE from its settled bed (breakage
as the scene says, no frames or movie), the bed benchmark (crater bench, by default
its 20,000-grain bed) and the same benchmark on the blow's own bed (its packing as the blow
began, from the blow's first snapshot, in the scene's container), all on T threads. Prints
each one's particle-steps per second, then the medians and the ratios blow / bench.
Interleaving matters on a shared machine: the same run varies by 20 % from minute to
minute, so the benches sit beside each blow. Each bench does as many particle-steps as the
blow did, so that both last about as long and meet the machine's load alike (a short bench
beside a long blow would be judged by a sample where the blow gets the average), and the
order alternates: blow first in odd rounds, last in even ones. Besides the medians, the
pooled rates (all particle-steps over all seconds) are compared.

  --rounds K       pairs of runs (default $rounds)
  --threads T      OpenMP threads of both (default $threads)
  --blow-time S    simulated seconds of the blow (default $blow_time: the impact and the
                   breakage, when neighbour rebuilds are most frequent)
  --bench-steps N  timed steps of the bench on the blow's bed (default: as many as the
                   blow took); the bed benchmark does as many particle-steps
                   (--concurrent: N/4 and N/16 steps a bench, default N = 10000)
  --bench-particles N
                   grains of the bed benchmark (crater bench --particles, default
                   $bench_particles; its first run settles and caches that bed)
  --scene FILE     the blow's scene (default scenes/paper.yaml)
  --beds DIR       where the settled bed is kept (default out/beds; the first run
                   settles it, which takes half an hour for the paper's bed)
  --crater PATH    the crater binary (default build/src/crater)
  --workdir DIR    run directories (default out/blow-vs-bench)
  --concurrent     instead: the blow on one thread and, on the other core at the same
                   time, both benches one after the other on one thread each, for as long
                   as the blow runs (only benches that finished while it ran count). Both
                   then meet the same load from the rest of the machine, which moves rates
                   by tens of per cent from minute to minute; the ratios are per blow
                   against the median of its benches.
EOF
}

die() { echo "blow_vs_bench.sh: $*" >&2; exit 1; }
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --concurrent) concurrent=1; shift ;;
    --rounds|--threads|--blow-time|--bench-steps|--bench-particles|--scene|--beds|--crater|--workdir)
      [ $# -ge 2 ] || { echo "blow_vs_bench.sh: $1 needs a value" >&2; exit 2; }
      case "$1" in
        --rounds) rounds=$2 ;; --threads) threads=$2 ;; --blow-time) blow_time=$2 ;;
        --bench-steps) bench_steps=$2 ;; --bench-particles) bench_particles=$2 ;;
        --scene) scene=$2 ;; --beds) beds=$2 ;;
        --crater) crater=$2 ;; --workdir) workdir=$2 ;;
      esac
      shift 2 ;;
    *) echo "blow_vs_bench.sh: unknown option '$1' (--help)" >&2; exit 2 ;;
  esac
done
[ -x "$crater" ] || die "no crater binary at $crater (build first, or --crater)"
command -v python3 >/dev/null || die "python3 is needed"
mkdir -p "$workdir"

field() { python3 -c 'import json, sys; print(json.loads(sys.argv[1])[sys.argv[2]])' "$1" "$2"; }

# the blow's bed as crater bench reads it (x,y,z,r), from a blow's first snapshot
bed_csv() {
  python3 - "$1" "$2" "$repo/tests/tools" <<'EOF'
import sys
sys.path.insert(0, sys.argv[3])
from breakage_map import read_vtp
a = read_vtp(sys.argv[1])
pts, r = a["Points"], a["radius"]
with open(sys.argv[2], "w") as f:
    f.write("x,y,z,r\n")
    for i in range(len(r)):
        f.write("%r,%r,%r,%r\n" % (pts[3 * i], pts[3 * i + 1], pts[3 * i + 2], r[i]))
EOF
}
# the scene's container, for the bench on its bed
container=$("$crater" check "$scene" | python3 -c '
import re, sys
block = re.search(r"^container:\n((?:  .*\n)+)", sys.stdin.read(), re.M).group(1)
value = lambda key: re.search(r"^  %s: *(\S+)" % key, block, re.M).group(1)
print("--set container.diameter=%s --set container.height=%s" % (value("diameter"), value("height")))')

# run_blow DIR THREADS [SECONDS]: blow 1 of the scene, cut at SECONDS (default --blow-time)
run_blow() {
  rm -rf "$1"
  "$crater" run "$scene" --set tamping.blows=1 --set tamping.max_blow_time="${3:-$blow_time}" \
    --threads "$2" --no-render --quiet --beds "$beds" -o "$1"
}
# bench_json THREADS STEPS [BENCH OPTIONS]: the bench's JSON line
bench_json() { "$crater" bench --threads "$1" --steps "$2" "${@:3}" --quiet | tail -n 1; }
# bench_rate THREADS STEPS [BENCH OPTIONS]: the bench's particle-steps per second
bench_rate() { field "$(bench_json "$@")" particle_steps_per_s; }

median() { python3 -c 'import statistics, sys; print(statistics.median(float(x) for x in sys.argv[1:]))' "$@"; }

if [ "$concurrent" = 1 ]; then
  [ "$bench_steps" -gt 0 ] || bench_steps=10000
  if [ ! -f "$workdir/bed.csv" ]; then # the blow's bed, from a blow cut short
    run_blow "$workdir/bed-run" 1 0.001
    bed_csv "$workdir/bed-run/snapshots/snapshot_000000.vtp" "$workdir/bed.csv"
  fi
  ratios_bench=() ratios_bed=()
  for k in $(seq 1 "$rounds"); do
    run="$workdir/blow-$k"
    run_blow "$run" 1 &
    blow_pid=$!
    bench=() bed=()
    while kill -0 "$blow_pid" 2>/dev/null; do
      rate=$(bench_rate 1 "$((bench_steps / 4))" --particles "$bench_particles")
      kill -0 "$blow_pid" 2>/dev/null && bench+=("$rate")
      # shellcheck disable=SC2086
      rate=$(bench_rate 1 "$((bench_steps / 16))" --packing "$workdir/bed.csv" $container)
      kill -0 "$blow_pid" 2>/dev/null && bed+=("$rate")
    done
    wait "$blow_pid" || die "the blow failed (see $run)"
    blow=$(field "$(cat "$run/summary.json")" particle_steps_per_s)
    if [ ${#bench[@]} -eq 0 ] || [ ${#bed[@]} -eq 0 ]; then die "no bench finished during the blow (--blow-time longer)"; fi
    mb=$(median "${bench[@]}") md=$(median "${bed[@]}")
    ratios_bench+=("$(python3 -c "print($blow / $mb)")") ratios_bed+=("$(python3 -c "print($blow / $md)")")
    echo "round $k (one thread each, at the same time): blow $blow  bench $mb (median of ${#bench[@]})" \
      " bench on the blow's bed $md (median of ${#bed[@]}) particle-steps/s"
  done
  python3 - "${ratios_bench[*]}" "${ratios_bed[*]}" <<'EOF'
import statistics, sys
bench, bed = ([float(x) for x in a.split()] for a in sys.argv[1:3])
m = statistics.median
print("blow / bench %.3f (per round: %s)" % (m(bench), " ".join("%.3f" % x for x in bench)))
print("blow / bench on the blow's bed %.3f (per round: %s)" % (m(bed), " ".join("%.3f" % x for x in bed)))
EOF
  exit 0
fi

# particle_steps JSON: particles x steps of a bench's line
particle_steps() { python3 -c 'import json, sys; j = json.loads(sys.argv[1]); print(j["particles"] * j["steps"])' "$1"; }

runs="$workdir/runs.txt" # a line per run: kind, particle-steps, seconds
: >"$runs"
do_blow() { # the blow of round $1
  local run="$workdir/blow-$1" summary
  run_blow "$run" "$threads"
  summary=$(cat "$run/summary.json")
  blow_rate=$(field "$summary" particle_steps_per_s)
  blow_steps=$(field "$summary" steps)
  local wall
  wall=$(python3 -c 'import json, sys; print(json.loads(sys.argv[1])["wall_seconds"]["run"])' "$summary")
  echo "blow $(python3 -c "print($blow_rate * $wall)") $wall" >>"$runs"
  [ -f "$workdir/bed.csv" ] || bed_csv "$run/snapshots/snapshot_000000.vtp" "$workdir/bed.csv"
}
do_benches() { # both benches, as many particle-steps as the last blow
  local steps=$bench_steps line
  [ "$steps" -gt 0 ] || steps=$blow_steps
  # shellcheck disable=SC2086
  line=$(bench_json "$threads" "$steps" --packing "$workdir/bed.csv" $container)
  bed_rate=$(field "$line" particle_steps_per_s)
  local ps
  ps=$(particle_steps "$line")
  echo "bed $ps $(field "$line" seconds)" >>"$runs"
  line=$(bench_json "$threads" "$(python3 -c "print(max(1, round($ps / $bench_particles)))")" --particles "$bench_particles")
  bench_rate=$(field "$line" particle_steps_per_s)
  echo "bench $(particle_steps "$line") $(field "$line" seconds)" >>"$runs"
}
for k in $(seq 1 "$rounds"); do
  if [ $((k % 2)) = 1 ]; then
    do_blow "$k"
    do_benches
  else
    do_benches
    do_blow "$k"
  fi
  echo "round $k ($(date -u +%H:%M:%S) UTC): blow $blow_rate  bench $bench_rate  bench on the blow's bed $bed_rate particle-steps/s"
done
python3 - "$runs" <<'EOF'
import statistics, sys
rows = [line.split() for line in open(sys.argv[1])]
kinds = ("blow", "bench", "bed")
runs = {k: [(float(ps), float(s)) for kind, ps, s in rows if kind == k] for k in kinds}
rate = {k: [ps / s for ps, s in runs[k]] for k in kinds}
pooled = {k: sum(ps for ps, _ in runs[k]) / sum(s for _, s in runs[k]) for k in kinds}
m = statistics.median
print("median particle-steps/s: blow %.4g, bench %.4g, bench on the blow's bed %.4g"
      % (m(rate["blow"]), m(rate["bench"]), m(rate["bed"])))
print("pooled particle-steps/s: blow %.4g, bench %.4g, bench on the blow's bed %.4g"
      % (pooled["blow"], pooled["bench"], pooled["bed"]))
for k, name in (("bench", "bench"), ("bed", "bench on the blow's bed")):
    per = [b / a for a, b in zip(rate[k], rate["blow"])]
    print("blow / %s: median of rounds %.3f (per round: %s), pooled %.3f"
          % (name, m(per), " ".join("%.3f" % x for x in per), pooled["blow"] / pooled[k]))
EOF
