"""crater bench: the shipped bed is the one the bench would settle, and the JSON line reports
speed and memory.

- The default bed comes from inside the binary (no settling): if a change to the bench's bed
  (a bed-defining default, the bench's constants) makes the shipped bed stale, the bench would
  silently settle for a quarter of an hour on every new machine, and this test fails instead
  (make the bed again with `crater bench --write-bed src/app/bench_bed.bin`).
- The shipped bed is a settled bed: its grains are read independently here (the format is
  documented in src/app/bench_bed.c) and checked for what settling leaves: every grain in
  the container, no two overlapping by more than a small fraction of the radius, the packing
  fraction of a random packing.
- Peak resident memory is reported, and the bed's share (above the program's memory at
  start: its libraries) stays under 1 KiB per grain.
- tests/bench/tile_bed.py makes a larger bed the bench accepts."""
import json
import math
import os
import subprocess
import sys

import cratertest as t

sys.path.insert(0, os.path.join(t.SOURCE, "tests", "bench"))
from tile_bed import MAGIC, read_bench_bed  # the documented layout, read in Python

work = t.workdir("bench-cli")


def bench(args):
    p = t.run(["bench", "--quiet", "--cache", os.path.join(work, "cache")] + args)
    return json.loads(p.stdout.strip().splitlines()[-1]), p


# the shipped bed, read here from its documented layout
shipped = os.path.join(t.SOURCE, "src", "app", "bench_bed.bin")
t.check(open(shipped, "rb").read(len(MAGIC)) == MAGIC, "bench_bed.bin starts with its magic line")
grains, radius = read_bench_bed(shipped)
n = len(grains)
t.check(n == 20000 and radius == 0.04, "the shipped bed holds 20,000 grains of r = 0.04 m")
x, y, z = ([g[c] for g in grains] for c in range(3))
R = 0.875
t.check(all(math.hypot(x[i], y[i]) <= R - radius + 1e-3 * radius and z[i] >= radius * (1 - 1e-3) for i in range(n)),
        "every shipped grain lies inside the bench's cylinder (R = 0.875 m) and above the platen")
# overlaps by a cell grid: the bed's static load gives about 0.03 mm at the bottom (20 kPa
# on a grain's 2r x 2r over k = 5e6 N/m); the elastic bench bed still rings a little when its
# 10 s of settling end (ratio about 3e-3), and its deepest overlap is 0.36 mm: under 2 % of r
cell, grid, worst = 2 * radius, {}, 0.0
for i in range(n):
    key = (int(x[i] // cell), int(y[i] // cell), int(z[i] // cell))
    grid.setdefault(key, []).append(i)
for (cx, cy, cz), members in grid.items():
    for i in members:
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for j in grid.get((cx + dx, cy + dy, cz + dz), ()):
                        if j > i:
                            d = math.sqrt((x[i] - x[j]) ** 2 + (y[i] - y[j]) ** 2 + (z[i] - z[j]) ** 2)
                            worst = max(worst, 2 * radius - d)
t.check(0 < worst < 0.02 * radius, "the shipped grains touch and overlap by at most 2 %% of r (deepest %.3g mm)" % (1e3 * worst))
# packing fraction in a core away from the wall, the platen and the free surface
top = sorted(z)[int(0.98 * n)]
core = [i for i in range(n) if math.hypot(x[i], y[i]) < R - 0.2 and 0.2 < z[i] < top - 0.2]
volume = math.pi * (R - 0.2) ** 2 * (top - 0.4)
phi = len(core) * 4 / 3 * math.pi * radius ** 3 / volume
t.check(0.55 < phi < 0.66, "the shipped bed's core packs like a settled random packing (fraction %.3f)" % phi)

# the bench uses it, without settling, and reports memory
j, p = bench(["--steps", "20", "--relax", "0", "--threads", "1"])
t.check(j["bed"] == "shipped", "the default bench bed is the shipped one (got %r: if it settled, the shipped "
        "bed is stale for this build; remake it with crater bench --write-bed src/app/bench_bed.bin)" % j["bed"])
t.check(j["particles"] == 20000, "the bench ran on 20,000 grains")
t.check(3.5 < j["contacts_per_particle"] < 5.0,
        "the shipped bed is as connected as a settled bed (%.2f contacts per grain)" % j["contacts_per_particle"])
t.check(0 < j["startup_rss_bytes"] < j["peak_rss_bytes"] and
        j["bytes_per_particle"] == round((j["peak_rss_bytes"] - j["startup_rss_bytes"]) / j["particles"], 1),
        "peak resident memory, the program's at start and the bed's bytes per grain are reported (%.0f bytes per grain)"
        % j["bytes_per_particle"])
t.check(j["bytes_per_particle"] < 1024, "under 1 KiB per grain at 20,000 grains")

# a changed bed-defining key is not served the shipped bed
j, _ = bench(["--steps", "2", "--relax", "0", "--particles", "300", "--set", "settle.max_time=0.01"])
t.check(j["bed"] == "settled" and j["particles"] == 300, "another bed is settled, not taken from the shipped one")

# tile_bed.py: a bigger bed from tiles of the shipped one, accepted by the bench's packing checks
out = os.path.join(work, "tiled.csv")
tiler = subprocess.run([sys.executable, os.path.join(t.SOURCE, "tests", "bench", "tile_bed.py"), "45000", out],
                       capture_output=True, text=True)
t.check(tiler.returncode == 0, "tile_bed.py made a 45,000-grain bed" + ("" if tiler.returncode == 0 else ": " + tiler.stderr))
if tiler.returncode == 0:
    opts = tiler.stdout.split("#")[0].split()
    j, _ = bench(["--steps", "2", "--relax", "0", "--threads", "1"] + opts)
    t.check(j["bed"] == "packing" and 40000 < j["particles"] < 50000,
            "crater bench accepts the tiled bed (%d grains)" % j["particles"])
t.finish("test_bench_cli")
