#!/usr/bin/env python3
"""The strike in slow motion: output.impact_frames and output.impact_every add output steps
(with snapshots) while the hammer strikes, and change nothing else.

- Two runs of the same scene, one with neither key, one with impact_frames 20 and
  impact_every 4 ms: blows.csv, timeseries.csv, psd.csv and profiles.csv are byte-identical
  (outputs only read the state).
- In the second, each blow's strike (from the first row of timeseries.csv with an impact
  stress to the first row after it where the hammer no longer moves down) holds at least 20
  snapshots, none more than impact_every apart; the first run has only a few there.

usage: test_impact_outputs.py CRATER SOURCE_DIR
"""
import filecmp
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cratertest as ct  # noqa: E402

FRAMES, EVERY = 20, 0.004
work = ct.workdir("test_impact_outputs")
scene = os.path.join(work, "small.yaml")
with open(scene, "w") as f:
    f.write("""name: small
seed: 3
container: {diameter: 0.8, height: 1.0}
particles: {count: 600}
settle: {max_time: 1.5}
hammer: {diameter: 0.3, height: 0.15, guided: true, damping: 0}
tamping: {drop_height: 4.0, blows: 2, max_blow_time: 0.15, lift_time: 0.1}
breakage: {enabled: true, dispersal: bulking, measure: {diameter: 0.4, height: 0.3}}
output: {every: 0.01, snapshot_every: 0.05, settle_every: 0.05}
""")
plain, slow = os.path.join(work, "plain"), os.path.join(work, "slow")
ct.run(["run", scene, "-o", plain, "--no-render", "--force", "--threads", "1"])
ct.run(["run", scene, "-o", slow, "--no-render", "--force", "--threads", "1",
        "--set", f"output.impact_frames={FRAMES}", "--set", f"output.impact_every={EVERY}"])

for name in ("blows.csv", "timeseries.csv", "psd.csv", "profiles.csv"):
    ct.check(filecmp.cmp(os.path.join(plain, name), os.path.join(slow, name), shallow=False),
             f"{name} is byte-identical with and without the strike's output steps")


def snapshot_times(run):
    pvd = open(os.path.join(run, "snapshots", "snapshots.pvd")).read()
    return [float(t) for t, part, _ in re.findall(r'timestep="([^"]+)" group="" part="(\d)" file="([^"]+)"', pvd)
            if part == "0"]


series = ct.rows(os.path.join(slow, "timeseries.csv"))
times = {"plain": snapshot_times(plain), "slow": snapshot_times(slow)}
row_dt = series[1]["t"] - series[0]["t"]
for blow in (1, 2):
    rows = [r for r in series if r["blow"] == blow]
    start = next(r["t"] for r in rows if r["hammer_stress"] > 0)
    stop = next(r["t"] for r in rows if r["t"] > start and r["hammer_vz"] >= 0)
    # the rows are output.series_every apart: the strike's ends are known to a row
    inside = {k: [t for t in v if start - row_dt <= t <= stop + row_dt] for k, v in times.items()}
    ct.check(len(inside["slow"]) >= FRAMES,
             f"blow {blow}: the strike ({1e3 * (stop - start):.1f} ms) holds {len(inside['slow'])} snapshots "
             f"with output.impact_frames {FRAMES} (at least {FRAMES})")
    gaps = [b - a for a, b in zip(inside["slow"], inside["slow"][1:])]
    # a grid point is taken at the first time step on or past it: a gap may exceed EVERY by a step
    dt = max(r["dt"] for r in rows)
    ct.check(gaps and max(gaps) <= EVERY + 1.01 * dt,
             f"blow {blow}: no two of them more than output.impact_every (and a time step) apart: largest gap "
             f"{1e3 * max(gaps or [0]):.4f} ms, dt {1e3 * dt:.4f} ms")
    ct.check(len(inside["plain"]) < FRAMES // 2,
             f"blow {blow}: without the keys only {len(inside['plain'])} snapshots fall in the strike")
ct.finish("test_impact_outputs")
