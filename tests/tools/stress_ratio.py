#!/usr/bin/env python3
"""Peak impact stress of each blow against the momentum estimate, from a run's time series.

usage: stress_ratio.py RUN_DIR [--mass M] [--diameter D] [--drop-height H] [--gravity G]

For each blow: the contact duration T is the time over which the hammer's speed falls from
0.95 v0 to 0.05 v0 (the bed takes the central 90 % of its momentum), the estimate of the mean
stress is 0.9 M v0 / (T A) with A the base area, and the ratio is peak / estimate (the issue
asks for a factor of two). The same measure as tests/test_tamping_physics.py. Defaults: the
paper's hammer (7800 kg/m3, 0.5 m x 0.2 m: M = 306.3 kg), H = 10 m, g = 9.8.
"""
import argparse
import csv
import math
import os


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--mass", type=float, default=7800 * math.pi * 0.25 ** 2 * 0.2)
    ap.add_argument("--diameter", type=float, default=0.5)
    ap.add_argument("--drop-height", type=float, default=10.0)
    ap.add_argument("--gravity", type=float, default=9.8)
    a = ap.parse_args()
    path = os.path.join(a.run_dir, "timeseries.csv")
    if not os.path.exists(path):  # a run still going
        path += ".partial"
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if None not in r.values() and "" not in r.values()]
    area = math.pi * (0.5 * a.diameter) ** 2
    v0 = math.sqrt(2 * a.gravity * a.drop_height)
    for blow in sorted({int(r["blow"]) for r in rows}):
        rs = [(float(r["t"]), float(r["hammer_vz"]), float(r["hammer_stress"])) for r in rows if int(r["blow"]) == blow]
        t5 = next((t for t, vz, _ in rs if vz > -0.95 * v0), None)
        t95 = next((t for t, vz, _ in rs if vz > -0.05 * v0), None)
        if t5 is None or t95 is None or t95 <= t5:
            continue
        peak = max(s for _, _, s in rs)
        estimate = 0.9 * a.mass * v0 / ((t95 - t5) * area)
        print(f"blow {blow}: T = {1e3 * (t95 - t5):.1f} ms, estimate {estimate / 1e6:.3g} MPa, "
              f"peak {peak / 1e6:.3g} MPa, ratio {peak / estimate:.2f}")


if __name__ == "__main__":
    main()
