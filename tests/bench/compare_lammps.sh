#!/usr/bin/env bash
# Side-by-side speed of crater and LAMMPS on the identical settled bed (LAMMPS decks in tests/bench/lammps).
# See tests/bench/README.md. Run with --help for the options.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)

particles=20000
steps=5000
relax=2000
repeats=3
nsettle=40000
np=1
threads_list="1,2"
crater="$repo/build/src/crater"
workdir="$repo/out/lammps-bench"
decks="$here/lammps"
lmp=${LMP:-lmp}

usage() {
  cat <<EOF
usage: tests/bench/compare_lammps.sh [--particles 20000|73318] [--steps S] [--relax R]
                                     [--repeats K] [--np 2] [--threads LIST] [--nsettle N]
                                     [--crater PATH] [--workdir DIR] [--decks DIR]

Times LAMMPS (in.bed_measure) and crater bench on the identical settled bed, on this
machine, in one go, and prints particle-steps per second (medians) and their ratios.

  1. settles the bed in LAMMPS (in.bed_settle), unless WORKDIR already holds it
  2. writes it as a data file (in.restart2data) and converts the Atoms section to
     crater's packing CSV x,y,z,r (lammps_data_to_csv.py)
  3. LAMMPS: NRELAX=R untimed steps, then K timed repeats of S steps, on 1 core
     (and on NP ranks with --np NP); rate = N*S/T from each "Loop time" line
  4. crater bench --packing CSV --steps S --relax R --threads T, K times per thread count,
     threads bound to cores (OMP_PROC_BIND=close OMP_PLACES=cores) as the LAMMPS ranks are
     (thread counts interleaved), rate = particle_steps_per_s of the JSON line

  --particles N   20000 (cylinder radius 0.875 m, default) or 73318 (1.75 m, top
                  boundary fs, as in.bed_settle documents)
  --steps S       timed steps per repeat, both codes (default $steps)
  --relax R       untimed steps before timing, both codes (default $relax)
  --repeats K     timed repeats per configuration; the median is reported (default $repeats)
  --np NP         also run LAMMPS on NP MPI ranks (mpirun --bind-to core); default: 1 core only
  --threads LIST  crater thread counts, comma-separated (default $threads_list)
  --nsettle N     LAMMPS settling steps (default $nsettle; 2000 more follow without damping)
  --crater PATH   crater binary (default build/src/crater of this checkout)
  --workdir DIR   decks, logs and the cached bed (default out/lammps-bench of this checkout);
                  delete bed<N>-s<NSETTLE>.* there to settle again
  --decks DIR     the LAMMPS decks (default tests/bench/lammps of this checkout)
  LMP=...         environment: the LAMMPS binary (default lmp)

Only ratios measured in one session mean anything: the machine's speed and load vary.
Exit status: 0 ok, 1 a run failed, 2 bad usage.
EOF
}

die_usage() { echo "compare_lammps.sh: $*" >&2; echo "(compare_lammps.sh --help)" >&2; exit 2; }
die() { echo "compare_lammps.sh: $*" >&2; exit 1; }
is_int() { [[ $1 =~ ^[1-9][0-9]*$ ]]; }

while [[ $# -gt 0 ]]; do
  opt=$1
  case $opt in
    -h|--help) usage; exit 0 ;;
    --particles|--steps|--relax|--repeats|--np|--threads|--nsettle|--crater|--workdir|--decks)
      [[ $# -ge 2 ]] || die_usage "$opt needs a value"
      val=$2; shift 2
      case $opt in
        --particles) particles=$val ;;
        --steps) steps=$val ;;
        --relax) relax=$val ;;
        --repeats) repeats=$val ;;
        --np) np=$val ;;
        --threads) threads_list=$val ;;
        --nsettle) nsettle=$val ;;
        --crater) crater=$val ;;
        --workdir) workdir=$val ;;
        --decks) decks=$val ;;
      esac ;;
    *) die_usage "unknown argument '$opt'" ;;
  esac
done

case $particles in
  20000) rcyl=0.875; zb=f ;;
  73318) rcyl=1.75; zb=fs ;;
  *) die_usage "--particles must be 20000 or 73318, got '$particles'" ;;
esac
is_int "$steps" || die_usage "--steps must be a positive integer, got '$steps'"
[[ $relax =~ ^[0-9]+$ ]] || die_usage "--relax must be a non-negative integer, got '$relax'"
is_int "$repeats" || die_usage "--repeats must be a positive integer, got '$repeats'"
is_int "$np" || die_usage "--np must be a positive integer, got '$np'"
is_int "$nsettle" || die_usage "--nsettle must be a positive integer, got '$nsettle'"
[[ $threads_list =~ ^[1-9][0-9]*(,[1-9][0-9]*)*$ ]] || die_usage "--threads must be a list like 1,2, got '$threads_list'"
IFS=, read -r -a threads <<<"$threads_list"

command -v python3 >/dev/null || die "python3 is needed"
command -v "$lmp" >/dev/null || die "LAMMPS binary '$lmp' not found (Debian package lammps)"
if [[ $np -gt 1 ]]; then command -v mpirun >/dev/null || die "mpirun not found (Debian package openmpi-bin)"; fi
[[ -x $crater ]] || die "crater binary '$crater' not found (build it, or pass --crater PATH)"
crater=$(cd "$(dirname "$crater")" && pwd)/$(basename "$crater")
for deck in in.bed_settle in.restart2data in.bed_measure; do
  [[ -f $decks/$deck ]] || die "$decks/$deck not found (pass --decks DIR)"
done

mkdir -p "$workdir"
workdir=$(cd "$workdir" && pwd)
for deck in in.bed_settle in.restart2data in.bed_measure; do
  rm -f "$workdir/$deck" && cp "$decks/$deck" "$workdir/$deck" && chmod u+w "$workdir/$deck" # shared copies are read-only
done
cd "$workdir"

stamp=$(date -u +%Y%m%dT%H%M%SZ)
bed="bed${particles}-s${nsettle}"

log() { echo "== $*" >&2; }
load() { # prints the load averages and notes the 1-minute one for the table's warning
  local l
  l=$(cut -d' ' -f1-3 /proc/loadavg)
  echo "${l%% *}" >>"$bed.loads.$stamp"
  echo "$l"
}

log "$(date -u '+%Y-%m-%d %H:%M:%S UTC'), $(nproc --all) cores, load average $(load); work folder $workdir"
log "crater $crater ($(git -C "$repo" describe --always --dirty 2>/dev/null || echo 'not a git checkout')); LAMMPS $("$lmp" -h 2>/dev/null | sed -n 's/.*Simulator - //p' | head -n 1 || true)"

# 1. settle (cached)
if [[ -s $bed.restart ]]; then
  log "reusing the settled bed $workdir/$bed.restart"
else
  log "settling $particles spheres in LAMMPS ($nsettle + 2000 steps; minutes)"
  t0=$(date +%s)
  "$lmp" -in in.bed_settle -var NTARGET "$particles" -var NSETTLE "$nsettle" -var RCYL "$rcyl" \
    -var ZB "$zb" -var RESTART "$bed.restart.tmp" -log "$bed.settle.log" -screen none \
    || die "LAMMPS settling failed (see $workdir/$bed.settle.log)"
  mv "$bed.restart.tmp" "$bed.restart"
  log "settled in $(( $(date +%s) - t0 )) s; last thermo line (step atoms ke rke contacts/atom zmax cpu):"
  log "  $(awk '$1 ~ /^[0-9]+$/ && NF == 7 { last = $0 } END { print last }' "$bed.settle.log")"
fi

# 2. data file, 3. crater's CSV (both derived from the restart, redone if older)
if [[ ! -s $bed.data || $bed.data -ot $bed.restart ]]; then
  "$lmp" -in in.restart2data -var R "$bed.restart" -var D "$bed.data" -log "$bed.restart2data.log" -screen none \
    || die "LAMMPS write_data failed (see $workdir/$bed.restart2data.log)"
fi
if [[ ! -s $bed.csv || $bed.csv -ot $bed.data || $bed.csv -ot $here/lammps_data_to_csv.py ]]; then
  python3 "$here/lammps_data_to_csv.py" "$bed.data" "$bed.csv" || die "converting $bed.data failed"
fi
n_csv=$(( $(wc -l <"$bed.csv") - 1 ))
[[ $n_csv -eq $particles ]] || die "$bed.csv has $n_csv spheres, expected $particles (spheres lost while settling?)"

# 4. LAMMPS: every "Loop time" after a "=== MEASURE" line is one timed repeat.
# Prints "median_rate contacts_per_particle rates..." (contacts from the last thermo line).
lammps_parse() {
  python3 - "$1" "$steps" "$particles" <<'EOF'
import re, statistics, sys
path, steps, atoms = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
loop = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
measuring, rates, col, contacts = False, [], None, float("nan")
for line in open(path, errors="replace"):
    if re.match(r"^=== MEASURE rep \d+ ===", line):
        measuring = True
        continue
    words = line.split()
    if words[:1] == ["Step"] and "c_avgc" in words:
        col = words.index("c_avgc")
        continue
    if col is not None and len(words) > col and re.match(r"^\d+$", words[0]):
        try:
            contacts = float(words[col])
        except ValueError:
            pass
    m = loop.match(line)
    if m:
        col = None
        if measuring:
            t, s, n = float(m.group(1)), int(m.group(3)), int(m.group(4))
            if s != steps or n != atoms:
                sys.exit("%s: a timed run had %d steps with %d atoms, expected %d with %d" % (path, s, n, steps, atoms))
            rates.append(n * s / t)
        measuring = False
if not rates:
    sys.exit("%s: no timed 'Loop time' line found" % path)
print("%.6g %.4f %s" % (statistics.median(rates), contacts, " ".join("%.4g" % r for r in rates)))
EOF
}

lammps_measure() { # ranks -> prints the parse line
  local ranks=$1 logf="$bed.measure-np$1.$stamp.log"
  local -a cmd=("$lmp")
  [[ $ranks -gt 1 ]] && cmd=(mpirun --allow-run-as-root -np "$ranks" --bind-to core "$lmp")
  log "LAMMPS, $ranks rank(s): $relax untimed + $repeats x $steps timed steps (load $(load))"
  "${cmd[@]}" -in in.bed_measure -var DATA "$bed.data" -var RCYL "$rcyl" -var NRELAX "$relax" \
    -var NMEAS "$steps" -var NREP "$repeats" -log "$logf" -screen none </dev/null >/dev/null \
    || die "LAMMPS measurement failed (see $workdir/$logf)"
  lammps_parse "$logf" || die "cannot read the timings in $workdir/$logf"
}

declare -A rate contacts runs
lammps_ranks=(1)
[[ $np -gt 1 ]] && lammps_ranks+=("$np")
for r in "${lammps_ranks[@]}"; do
  res=$(lammps_measure "$r")
  read -r med cpp all <<<"$res"
  rate[lammps,$r]=$med; contacts[lammps,$r]=$cpp; runs[lammps,$r]=$all
  log "  median $med particle-steps/s (repeats: $all), $cpp contacts per particle"
done

# 5. crater, thread counts interleaved so that slow drifts of the machine hit all alike,
#    threads bound to cores
crater_json="$bed.crater.$stamp.jsonl"
: >"$crater_json"
for ((k = 1; k <= repeats; k++)); do
  for t in "${threads[@]}"; do
    log "crater bench, $t thread(s), repeat $k/$repeats: $relax untimed + $steps timed steps (load $(load))"
    # threads bound to cores, as LAMMPS's ranks are (mpirun --bind-to core): on the
    # million-grain bed unbound threads ran 20 % slower (tests/bench/README.md)
    out=$(OMP_PROC_BIND=close OMP_PLACES=cores "$crater" bench --packing "$workdir/$bed.csv" --particles "$particles" --steps "$steps" --relax "$relax" \
      --threads "$t" --set "container.diameter=$(python3 -c "print(2*$rcyl)")" --quiet) \
      || die "crater bench failed: $out"
    printf '%s\n' "$out" >>"$bed.crater.$stamp.log"
    tail -n 1 <<<"$out" | python3 -c '
import json, sys
j = json.loads(sys.stdin.read())
for key in ("particles", "threads", "particle_steps_per_s", "contacts_per_particle"):
    if key not in j: sys.exit("crater bench: no %s in its JSON line" % key)
print(json.dumps(j))' >>"$crater_json" || die "crater bench printed no JSON line: $out"
  done
done
while read -r t med cpp all; do
  rate[crater,$t]=$med; contacts[crater,$t]=$cpp; runs[crater,$t]=$all
done < <(python3 - "$crater_json" "$particles" <<'EOF'
import json, statistics, sys
by = {}
for line in open(sys.argv[1]):
    j = json.loads(line)
    if j["particles"] != int(sys.argv[2]):
        sys.exit("crater bench ran %d particles, expected %s" % (j["particles"], sys.argv[2]))
    by.setdefault(j["threads"], []).append(j)
for t, js in sorted(by.items()):
    rates = [j["particle_steps_per_s"] for j in js]
    print(t, "%.6g" % statistics.median(rates), "%.4f" % statistics.median(j["contacts_per_particle"] for j in js),
          " ".join("%.4g" % r for r in rates))
EOF
)
for t in "${threads[@]}"; do
  [[ -n ${rate[crater,$t]:-} ]] || die "crater bench with --threads $t reported another thread count (see $crater_json)"
done

# 6. the table
log "done, load average $(load)"
python3 - "$particles" "$steps" "$repeats" "$(load)" "$(sort -g "$bed.loads.$stamp" | tail -n 1)" "$(nproc --all)" \
  "$(for k in "${!rate[@]}"; do echo "$k ${rate[$k]} ${contacts[$k]} ${runs[$k]}"; done)" <<'EOF'
import sys, time
particles, steps, repeats, load, max_load, cores, rows = sys.argv[1:8]
data = {}
for line in rows.splitlines():
    key, med, cpp, *runs = line.split()
    code, par = key.split(",")
    data[(code, int(par))] = (float(med), float(cpp), runs)
lmp1 = data[("lammps", 1)][0]
print()
print("crater vs LAMMPS, bed of %s spheres, %s timed steps x %s repeats (medians); %s; load average %s"
      % (particles, steps, repeats, time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), load))
print("%-7s %-10s %16s %9s %18s %18s  %s" % ("code", "parallel", "particle-steps/s", "ns/p-step",
      "crater/LAMMPS-1", "crater/LAMMPS-same", "contacts/particle"))
for (code, par) in sorted(data, key=lambda k: (k[0] != "lammps", k[1])):
    med, cpp, runs = data[(code, par)]
    unit = ("rank" if code == "lammps" else "thread") + ("s" if par > 1 else "")
    same = data.get(("lammps", par))
    r1 = "%.3f" % (med / lmp1) if code == "crater" else "-"
    rs = "%.3f" % (med / same[0]) if code == "crater" and same else "-"
    print("%-7s %-10s %16.4g %9.1f %18s %18s  %.2f" % ("LAMMPS" if code == "lammps" else "crater",
          "%d %s" % (par, unit), med, 1e9 / med, r1, rs, cpp))
for code, name in (("crater", "crater"), ("lammps", "LAMMPS")):
    pars = sorted(p for c, p in data if c == code)
    if 1 in pars:
        for p in pars[1:]:
            print("%s %d/1 speed-up: %.3f" % (name, p, data[(code, p)][0] / data[(code, 1)][0]))
if float(max_load) > int(cores) + 0.5:
    print("warning: the 1-minute load average reached %s on %s cores (this script adds at most %s):"
          " other work shared the cores, so these figures are unreliable, the multi-core ones most" % (max_load, cores, cores))
print("repeats: " + "; ".join("%s %d: %s" % (c, p, " ".join(data[(c, p)][2]))
      for c, p in sorted(data, key=lambda k: (k[0] != "lammps", k[1]))))
EOF
