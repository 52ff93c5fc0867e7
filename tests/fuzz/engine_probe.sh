#!/usr/bin/env bash
# The engine under ASan and UBSan (a CRATER_FUZZ build's crater), two probes:
#   elastic:   an undamped elastic bed at the largest time step allowed, settled and struck
#              once, with the force stage split between two threads at 200 grains;
#   multirate: a blow that breaks grains (raw dispersal: many breaks) with the fragments
#              sub-stepping (time.levels 3), on two threads.
# Exits non-zero on any sanitizer report (the fuzz build stops at the first) or a failed run.
# docs/reliability.md lists the probes.
#   tests/fuzz/engine_probe.sh BUILD_DIR        (CI: about a minute)
set -euo pipefail
build=${1:?usage: engine_probe.sh BUILD_DIR}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/crater-probe.XXXXXX")
export CRATER_THREAD_GRAIN=16 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
tiny="$here/../../scenes/tiny.yaml"
probe() { # NAME ARGS...: one run, its log checked for sanitizer reports
  local name=$1
  shift
  if "$build/src/crater" run "$tiny" "$@" --threads 2 --no-render --quiet -o "$work/$name" --beds "$work/beds-$name" \
       > "$work/$name.log" 2>&1 && ! grep -q "runtime error\|ERROR: AddressSanitizer" "$work/$name.log"; then
    echo "engine probe $name: no sanitizer report"
  else
    echo "engine probe $name: FAILED, see $work/$name.log" >&2
    tail -30 "$work/$name.log" >&2
    exit 1
  fi
}
probe elastic --set particles.count=200 --set particles.damping=0 --set particles.rh=1 --set time.safety=0.8 \
  --set settle.damping=-1 --set tamping.blows=1 --set settle.max_time=0.5
probe multirate --set particles.count=200 --set settle.max_time=0.5 --set tamping.blows=1 --set tamping.max_blow_time=0.1 \
  --set breakage.enabled=true --set breakage.dispersal=raw --set time.levels=3
rm -rf "$work"
