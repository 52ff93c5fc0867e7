"""Breakage stays where the hammer loads the bed (the paper: "breakage concentrates under the
impact point"), with relaxed dispersal (set explicitly; relax_time 3 ms).

One 10 m blow on scenes/small.yaml (2,000 grains, 1.2 m across, 1.1 m deep) with breakage on
and a guided hammer. Expected from the physics, not from an earlier run:
  - no cascade: a blow of M g H = 30 kJ cannot crush the whole bed, and breaking releases
    contact energy rather than adding it, so the particle count stays well below what a
    cascade reaches (a push capped at F_lim instead of 2 % of it took a 2,000-grain bed to
    100,880 particles in 0.18 s);
  - the fragments lie under the hammer: at least 95 % of their mass lies within the hammer's
    radius (0.25 m) plus two grain diameters (0.41 m) of its axis, where fragments spread
    evenly over the bed (radius 0.6 m) would put (0.41 / 0.6)^2 = 47 % of it, and almost none
    (under 2 % of them: a few are thrown) lie in the outer ring beyond 0.45 m, which holds
    1 - (0.45 / 0.6)^2 = 44 % of the bed's area;
  - the energy balance closes to 1 % of M g H with the breakage energy booked.
The positions come from the run's last snapshot, decoded by tests/tools/breakage_map.py.
A number as third argument: the same blow and checks at that time.levels (multi-rate)."""
import math
import os
import sys

from cratertest import SOURCE, check, finish, rows, run, scene, workdir

sys.path.insert(0, os.path.join(SOURCE, "tests", "tools"))
from breakage_map import read_vtp  # noqa: E402

levels = int(sys.argv[3]) if len(sys.argv) > 3 else 0
work = workdir("breakage-local-multirate" if levels else "breakage-local")
out = os.path.join(work, "run")
run(["run", scene("small.yaml"), "-o", out, "--no-render", "--quiet", "--beds", os.path.join(work, "beds"),
     "--set", f"time.levels={levels}",
     "--set", "breakage.enabled=true", "--set", "tamping.blows=1", "--set", "tamping.drop_height=10",
     "--set", "tamping.max_blow_time=0.3", "--set", "hammer.guided=true",
     # relaxed dispersal, set here so that a change of the defaults does not change this test
     "--set", "breakage.dispersal=relaxed", "--set", "breakage.relax_time=0.003"])
blow = rows(os.path.join(out, "blows.csv"))[0]
snaps = sorted(f for f in os.listdir(os.path.join(out, "snapshots")) if f.startswith("snapshot_") and f.endswith(".vtp"))
a = read_vtp(os.path.join(out, "snapshots", snaps[-1]))
n = len(a["radius"])
ax, ay = a["hammer_axis_xy"]
frag_mass = frag_moment = near_mass = 0.0
outer = 0
for i in range(n):
    if a["generation"][i] == 0:
        continue
    x, y = a["Points"][3 * i], a["Points"][3 * i + 1]
    d = math.hypot(x - ax, y - ay)
    m = a["radius"][i] ** 3
    frag_mass += m
    frag_moment += m * d
    near_mass += m * (d <= 0.25 + 2 * 0.08)
    outer += d > 0.45
print(f"{int(blow['n_broken'])} breaks, {n} particles of 2000, fragment mass-weighted distance from the axis "
      f"{frag_moment / frag_mass if frag_mass else float('nan'):.3f} m, {outer} fragments beyond 0.45 m, "
      f"energy residual {blow['energy_residual']:.3g} J of {blow['drop_energy']:.4g} J")
check(blow["n_broken"] > 0, "the 10 m blow breaks grains")
check(n < 3 * 2000, "no cascade: fewer than 3x the grains after the blow")
near_share = near_mass / frag_mass if frag_mass else 0.0
print(f"{100 * near_share:.1f} % of the fragment mass within 0.41 m of the axis (an even spread: 47 %)")
check(near_share >= 0.95, "fragments lie under the hammer: 95 % of their mass within 0.41 m of the axis")
nfrag = sum(1 for g in a["generation"] if g > 0)
check(outer < 0.02 * nfrag, "under 2 % of the fragments in the outer ring of the bed")
check(abs(blow["energy_residual"]) < 0.01 * blow["drop_energy"], "energy balance closes to 1 % of M g H")
finish("test_breakage_local_multirate" if levels else "test_breakage_local")
