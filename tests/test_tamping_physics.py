"""Physics checks of the tamping sequence on a small bed (docs/model.md §7): the crater deepens with
every blow by shrinking increments, a higher drop digs deeper, the peak impact stress agrees
with the momentum estimate, and each blow's energy balance closes.

The hammer is guided (vertical motion only): in a bed this small (1.2 m across, 0.8 m deep) a
free hammer sinks 40 % of its diameter into loose grains and tips by 20-70 degrees, and a
re-placed level hammer then rests on the high side of a tilted crater. The free 6-DOF hammer
is checked in test_hammer and reported on the paper's bed in docs/paper-study.md."""
import math
import os

from cratertest import check, finish, rows, run, scene, workdir

work = workdir("tamping-physics")
beds = os.path.join(work, "beds")
common = ["--no-render", "--quiet", "--beds", beds, "--set", "tamping.blows=3", "--set", "tamping.max_blow_time=0.5",
          "--set", "hammer.guided=true"]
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

# Impact stress. Contact duration from the time series: the time over which the bed takes
# the central 90 % of the hammer's momentum (its speed falling from 0.95 v0 to 0.05 v0), so the
# momentum estimate of the mean stress is 0.9 M v0 / (T A). A peaked pulse has a peak above its
# mean (pi/2 for a half sine). The series holds the stress averaged over each row's interval
# (the peak is the highest such mean). Measured here: 1.4-1.7 at every blow (the bed settled
# for the 2.5 s it once had, whose top layer was still loose, gave 2.1-2.5 at the first).
# Independently of any duration, the stress history must integrate to the hammer's momentum
# plus the impulse of its weight (impulse-momentum).
M = 7800 * math.pi * 0.25 ** 2 * 0.2
A = math.pi * 0.25 ** 2
for H, blows_h in ((2, b2), (6, b6)):
    series = rows(os.path.join(work, "h%d" % H, "timeseries.csv"))
    v0 = math.sqrt(2 * 9.8 * H)
    dt_series = series[1]["t"] - series[0]["t"]
    for b in blows_h:
        rs = [r for r in series if r["blow"] == b["blow"]]
        t5 = next(r["t"] for r in rs if r["hammer_vz"] > -0.95 * v0)
        t95 = next(r["t"] for r in rs if r["hammer_vz"] > -0.05 * v0)
        T = t95 - t5
        estimate = 0.9 * M * v0 / (T * A)
        ratio = b["peak_stress"] / estimate
        # impulse until the hammer is (nearly) stopped, against the momentum it lost plus its weight's impulse
        t_start = rs[0]["t"]
        impulse = sum(r["hammer_stress"] * A * dt_series for r in rs if r["t"] <= t95)
        v_end = next(r["hammer_vz"] for r in rs if r["t"] >= t95)
        expected = M * (v_end + v0) + M * 9.8 * (t95 - t_start)
        print(f"H = {H} m, blow {b['blow']}: T = {T:.4f} s, estimate {estimate:.3g} Pa, peak {b['peak_stress']:.3g} Pa, "
              f"ratio {ratio:.2f}; impulse {impulse:.1f} N s, momentum + weight {expected:.1f} N s")
        check(abs(impulse - expected) < 0.08 * expected, f"H = {H} m blow {b['blow']}: stress history integrates to the momentum lost")
        check(1.0 <= ratio <= 2.0, f"H = {H} m blow {b['blow']}: peak within a factor of two of the momentum estimate")

# Energy balance over each blow: residual under 1 % of M g H.
for b in b2 + b6:
    check(abs(b["energy_residual"]) < 0.01 * b["drop_energy"],
          f"blow {b['blow']} at {b['drop_height']:g} m: energy residual {b['energy_residual']:.3g} J of M g H = {b['drop_energy']:.4g} J")
check(abs(b2[0]["drop_energy"] - M * 9.8 * 2) < 1e-6 * M * 9.8 * 2, "drop energy is M g H")

finish("test_tamping_physics")
