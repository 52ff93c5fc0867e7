"""Physics checks of the tamping sequence on a small bed (SPEC §1.5): the crater deepens with
every blow by shrinking increments, a higher drop digs deeper, the peak impact stress agrees
with the momentum estimate, and each blow's energy balance closes.

The hammer is guided (vertical motion only): in a bed this small (1.2 m across, 0.8 m deep) a
free hammer sinks 40 % of its diameter into loose grains and tips by 20-70 degrees, and a
re-placed level hammer then rests on the high side of a tilted crater. The free 6-DOF hammer
is checked in test_hammer and reported on the paper's bed in the README."""
import math
import os

from cratertest import check, finish, rows, run, scene, workdir

work = workdir("tamping-physics")
beds = os.path.join(work, "beds")
# every key the checks rely on is set here, whatever the scene defaults become
common = ["--no-render", "--quiet", "--beds", beds, "--set", "tamping.blows=3", "--set", "tamping.max_blow_time=0.5",
          "--set", "hammer.guided=true", "--set", "hammer.damping=0", "--set", "breakage.enabled=false"]
run(["run", scene("small.yaml"), "-o", os.path.join(work, "h2"), "--set", "tamping.drop_height=2"] + common)
run(["run", scene("small.yaml"), "-o", os.path.join(work, "h6"), "--set", "tamping.drop_height=6"] + common)
b2 = rows(os.path.join(work, "h2", "blows.csv"))
b6 = rows(os.path.join(work, "h6", "blows.csv"))

depths = [b["crater_depth"] for b in b2]
incs = [b["crater_increment"] for b in b2]
print("H = 2 m: crater depth per blow", depths, "increments", incs)
print("H = 6 m: crater depth per blow", [b["crater_depth"] for b in b6])
check(len(b2) == 3 and len(b6) == 3, "three blows each")
check(depths[0] > 0, "crater depth positive after the first blow")
check(all(depths[k + 1] > depths[k] for k in range(2)), "crater deepens with every blow")
check(all(incs[k + 1] < incs[k] for k in range(2)), "increments shrink")
check(all(b6[k]["crater_depth"] > b2[k]["crater_depth"] for k in range(3)), "higher drop, deeper crater at every blow")

# Impact stress. Impulse-momentum first, as an identity of the integrator: a row's
# hammer_stress is the mean over the steps since the row before of the vertical force from the
# grains over the base area A, and hammer_vz the velocity after the row's last step, so for a
# guided, undamped hammer (both set above) sum over rows of stress A (t_i - t_i-1) equals
# M (vz_b - vz_a) + M g (t_b - t_a) to rounding, from any row a to any later row b.
#
# Then the peak. Over the rows from the hammer's speed falling below 0.95 v0 to its falling
# below 0.05 v0 (the central 90 % of its momentum taken by the bed), the mean stress is, by the
# identity, (M (v_b - v_a) + M g T) / (T A). Bounds on the peak (the highest row) from the
# shape of the pulse, not from earlier runs: it is at least that mean (a maximum is never
# below its mean); and for a pulse that rises and falls without a second hump (a concave force
# history: the bed stiffens as it compacts, then the hammer rebounds) the peak is at most twice
# the mean of the whole pulse, and the central window, which leaves out the low tails, has the
# higher mean, so at most twice the window's mean too. Row means over 0.5 ms smooth the chatter
# of the grain contacts that would break concavity.
M = 7800 * math.pi * 0.25 ** 2 * 0.2
A = math.pi * 0.25 ** 2
g = 9.8
for H, blows_h in ((2, b2), (6, b6)):
    series = rows(os.path.join(work, "h%d" % H, "timeseries.csv"))
    v0 = math.sqrt(2 * g * H)
    for b in blows_h:
        # the blow's rows while the hammer is in (after a blow the lifted hammer's rows keep
        # the blow's number with hammer_z 0)
        rs = [r for r in series if r["blow"] == b["blow"] and r["hammer_z"] != 0]
        ia = next(i for i, r in enumerate(rs) if r["hammer_vz"] > -0.95 * v0)
        ib = next(i for i, r in enumerate(rs) if r["hammer_vz"] > -0.05 * v0)
        # the identity over the whole blow and over the window
        for first, last in ((0, len(rs) - 1), (ia, ib)):
            impulse = sum(rs[i]["hammer_stress"] * A * (rs[i]["t"] - rs[i - 1]["t"]) for i in range(first + 1, last + 1))
            momentum = M * (rs[last]["hammer_vz"] - rs[first]["hammer_vz"]) + M * g * (rs[last]["t"] - rs[first]["t"])
            print(f"H = {H} m, blow {b['blow']}, rows {first}..{last}: impulse {impulse:.6f} N s, "
                  f"momentum change + weight {momentum:.6f} N s")
            check(abs(impulse - momentum) <= 1e-6 * M * v0,
                  f"H = {H} m blow {b['blow']}: stress history integrates to the momentum lost (rows {first}..{last})")
        T = rs[ib]["t"] - rs[ia]["t"]
        mean = (M * (rs[ib]["hammer_vz"] - rs[ia]["hammer_vz"]) + M * g * T) / (T * A)
        peak = max(r["hammer_stress"] for r in rs[ia + 1:ib + 1])
        print(f"H = {H} m, blow {b['blow']}: T = {T:.4f} s, mean {mean:.4g} Pa, peak in the window {peak:.4g} Pa "
              f"(ratio {peak / mean:.2f}), blow's peak {b['peak_stress']:.4g} Pa")
        check(b["peak_stress"] >= peak, f"H = {H} m blow {b['blow']}: blows.csv's peak is the highest row")
        check(mean <= peak <= 2 * mean, f"H = {H} m blow {b['blow']}: peak between the mean and twice the mean")

# Energy balance over each blow: residual under 1 % of M g H.
for b in b2 + b6:
    check(abs(b["energy_residual"]) < 0.01 * b["drop_energy"],
          f"blow {b['blow']} at {b['drop_height']:g} m: energy residual {b['energy_residual']:.3g} J of M g H = {b['drop_energy']:.4g} J")
check(abs(b2[0]["drop_energy"] - M * 9.8 * 2) < 1e-6 * M * 9.8 * 2, "drop energy is M g H")

finish("test_tamping_physics")
