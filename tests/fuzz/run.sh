#!/usr/bin/env bash
# Runs every fuzz target of a CRATER_FUZZ build from a scratch copy of its seed corpus (the
# corpus in the tree is not modified). Exits non-zero when a target finds a crash, a leak,
# undefined behaviour or a hang (an input taking more than 10 s); the input is kept in the
# printed artifact folder.
#   tests/fuzz/run.sh BUILD_DIR --ci          what CI runs: a fixed seed and a fixed number of
#                                             inputs per target (about 80 s in all), so a pass
#                                             here is a pass there
#   tests/fuzz/run.sh BUILD_DIR [SECONDS]     SECONDS per target (default 13), a new random
#                                             seed each time: to look for new failures
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR [--ci | SECONDS]}
mode=${2:-13}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/crater-fuzz.XXXXXX")
# inputs per target under --ci: about 13 s each on a 2-core CI machine
declare -A ci_runs=([scene]=150000 [set]=80000 [packing]=600000 [vtp]=250000 [state]=600000
                    [view]=3000000)
status=0
for t in scene set packing vtp state view; do
  exe="$build/tests/fuzz/fuzz_$t"
  if [ ! -x "$exe" ]; then
    echo "fuzz_$t: not built" >&2
    status=1
    continue
  fi
  if [ "$mode" = --ci ]; then budget=(-seed=1 -runs="${ci_runs[$t]}")
  else budget=(-max_total_time="$mode"); fi
  mkdir -p "$work/$t/corpus" "$work/$t/artifacts"
  cp "$here/corpus/$t/"* "$work/$t/corpus/" 2>/dev/null || true
  if "$exe" "${budget[@]}" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
       -artifact_prefix="$work/$t/artifacts/" "$work/$t/corpus" > "$work/$t/log" 2>&1; then
    echo "fuzz_$t: $(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/$t/log" | grep -o '[0-9]*$') inputs, no failure"
  else
    echo "fuzz_$t: FAILED, see $work/$t/log and $work/$t/artifacts/" >&2
    tail -30 "$work/$t/log" >&2
    status=1
  fi
done
[ "$status" -eq 0 ] && rm -rf "$work"
exit "$status"
