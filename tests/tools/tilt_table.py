#!/usr/bin/env python3
"""The hammer's tilt and crater depth blow by blow, for each run of a study (or one run).

usage: tilt_table.py DIR [DIR ...]

DIR is a run folder or a study folder (its run folders are taken in name order). For each
blow: the crater depth and the drop's start height over the previous blow's rest height
(blows.csv), the largest tilt of the hammer's axis from the vertical during the blow, and
the tilt when it ended (timeseries.csv, `hammer_tilt`, degrees). A guided hammer's tilt is 0
by construction. Runs still going are read from their .partial files. Prints Markdown.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runcsv import rows_of, run_dirs  # noqa: E402


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 2 if len(sys.argv) < 2 else 0
    for top in sys.argv[1:]:
        for run in run_dirs(top):
            blows = rows_of(run, "blows.csv")
            series = rows_of(run, "timeseries.csv")
            print(f"\n{os.path.basename(run)}\n")
            print("| blow | crater depth (m) | start height (m) | largest tilt (deg) | tilt at the end (deg) |")
            print("|---|---|---|---|---|")
            for b in blows:
                n = int(b["blow"])
                tilts = [float(r["hammer_tilt"]) for r in series
                         if int(float(r["blow"])) == n and r["hammer_tilt"] != "nan"]  # nan: lifted
                if not tilts:
                    continue
                print(f"| {n} | {float(b['crater_depth']):.3f} | {float(b['start_height']):.3f} | "
                      f"{max(tilts):.1f} | {tilts[-1]:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
