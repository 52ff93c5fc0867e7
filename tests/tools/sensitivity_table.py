#!/usr/bin/env python3
"""The sensitivity table: what each run's model choices gave, blow by blow and in all.

usage: sensitivity_table.py [--blows 1,2,5,10] DIR [DIR ...]

DIR is a run folder or a study folder (its run folders are taken in name order); a run still
going is read from its .partial files, a results folder's run from its thinned time series. Prints Markdown, one row per run:

- the run's label (its folder name) and the blows it has finished;
- the crater depth after each of the listed blows (m; "-" where the run has not got there);
- breaks: the grains broken over all its blows (blows.csv `n_broken`);
- particles: the grain count at the end of its last blow (timeseries.csv `n_particles`);
- injected: the energy the breaks put in, over all its blows (timeseries.csv
  `breakage_energy` at the end, J; negative when the breaks released more than they put in);
- sibling overlap: the largest, over its blows, of the siblings' remaining lens volume over
  the fragments' volume at the end of a blow (blows.csv `sibling_overlap`);
- the largest energy residual of a blow, as a fraction of that blow's drop energy;
- the blows that ended at `tamping.max_blow_time` rather than at rest (a duration within 1 ms
  of the largest, when that largest equals the scene's cut).
"""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runcsv import rows_of, run_dirs  # noqa: E402


def max_blow_time(run_dir):
    """tamping.max_blow_time of the run's resolved scene.yaml (None if not found)."""
    section = None
    with open(os.path.join(run_dir, "scene.yaml")) as f:
        for line in f:
            m = re.match(r"^(\w+):\s*$", line)
            if m:
                section = m.group(1)
                continue
            m = re.match(r"^\s+max_blow_time:\s*([0-9.eE+-]+)", line)
            if m and section == "tamping":
                return float(m.group(1))
    return None


def row_of(run_dir, wanted):
    blows = rows_of(run_dir, "blows.csv")
    series = rows_of(run_dir, "timeseries.csv")
    depth = {int(b["blow"]): float(b["crater_depth"]) for b in blows}
    cells = [os.path.basename(run_dir.rstrip("/")), str(len(blows))]
    cells += ["%.3f" % depth[k] if k in depth else "-" for k in wanted]
    cells.append(str(sum(int(float(b["n_broken"])) for b in blows)))
    done = [s for s in series if blows and int(s["blow"]) <= len(blows)]
    cells.append(str(int(float(done[-1]["n_particles"]))) if done else "-")
    cells.append("%.0f" % float(done[-1]["breakage_energy"]) if done else "-")
    cells.append("%.3f" % max(float(b["sibling_overlap"]) for b in blows) if blows else "-")
    residual = [abs(float(b["energy_residual"])) / float(b["drop_energy"]) for b in blows if float(b["drop_energy"]) > 0]
    cells.append("%.2f %%" % (100 * max(residual)) if residual else "-")
    cut = max_blow_time(run_dir)
    cuts = [b["blow"] for b in blows if cut is not None and float(b["duration"]) > cut - 1e-3]
    cells.append(", ".join(cuts) if cuts else "none")
    return cells


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 2 if len(argv) < 2 else 0
    wanted = [1, 2, 5, 10]
    args = argv[1:]
    if args[0] == "--blows":
        if len(args) < 3:
            print("sensitivity_table.py: --blows needs a list and at least one DIR", file=sys.stderr)
            return 2
        wanted = [int(k) for k in args[1].split(",")]
        args = args[2:]
    head = ["run", "blows"] + ["crater after %d (m)" % k for k in wanted] + [
        "breaks", "particles", "injected (J)", "sibling overlap", "largest residual", "cut blows"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for top in args:
        if not os.path.isdir(top):
            print("sensitivity_table.py: %s: not a folder" % top, file=sys.stderr)
            return 2
        for run in run_dirs(top):
            print("| " + " | ".join(row_of(run, wanted)) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
