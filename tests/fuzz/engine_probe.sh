#!/usr/bin/env bash
# The engine under ASan and UBSan (a CRATER_FUZZ build's crater): an undamped elastic bed at
# the largest time step allowed, settled and struck once, with the force stage split between
# two threads at 200 grains. Exits non-zero on any sanitizer report (the fuzz build stops at
# the first) or a failed run. docs/reliability.md lists the probes.
#   tests/fuzz/engine_probe.sh BUILD_DIR        (CI: about a minute)
set -euo pipefail
build=${1:?usage: engine_probe.sh BUILD_DIR}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/crater-probe.XXXXXX")
export CRATER_THREAD_GRAIN=16 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
if "$build/src/crater" run "$here/../../scenes/tiny.yaml" --set particles.count=200 --set particles.damping=0 \
     --set particles.rh=1 --set time.safety=0.8 --set settle.damping=-1 --set tamping.blows=1 \
     --set settle.max_time=0.5 --threads 2 --no-render --quiet -o "$work/run" --beds "$work/beds" > "$work/log" 2>&1 &&
   ! grep -q "runtime error\|ERROR: AddressSanitizer" "$work/log"; then
  echo "engine probe: no sanitizer report"
  rm -rf "$work"
else
  echo "engine probe: FAILED, see $work/log" >&2
  tail -30 "$work/log" >&2
  exit 1
fi
