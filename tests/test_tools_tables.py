#!/usr/bin/env python3
"""The table scripts of tests/tools that docs/paper-study.md's tables come from
(sensitivity_table.py, tilt_table.py), on run folders written here by hand, each cell checked
against the value worked out from those few rows.

usage: test_tools_tables.py WORK_DIR"""
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cratertest import check, finish  # noqa: E402

tools = os.path.join(os.path.dirname(os.path.abspath(__file__)), "tools")
work = os.path.join(sys.argv[1], "tools_tables")
shutil.rmtree(work, ignore_errors=True)


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


BLOWS = ("blow,drop_height,crater_depth,crater_increment,peak_stress,n_broken,br,duration,impact_velocity,"
         "drop_energy,energy_residual,start_height,first_contact_radius,sibling_overlap\n")
SERIES = "t,blow,hammer_z,n_particles,breakage_energy,hammer_tilt\n"
SCENE = "name: x\ntamping:\n  drop_height: 10\n  max_blow_time: 1.5\nbreakage:\n  max_blow_time: 9\n"

# a finished run of two blows: the second cut at max_blow_time (1.5 s), residuals 30 J and
# 60 J of 30 kJ, 10 and 5 breaks, sibling overlap 0.04 then 0.02
run = os.path.join(work, "study", "a-run")
write(os.path.join(run, "scene.yaml"), SCENE)
write(os.path.join(run, "blows.csv"), BLOWS +
      "1,10,0.1234,0.1234,2e6,10,0.2,0.6,14,30000,30,0.002,0.1,0.04\n"
      "2,10,0.2,0.0766,3e6,5,0.3,1.5,14,30000,-60,0.05,0.2,0.02\n")
write(os.path.join(run, "timeseries.csv"), SERIES +
      "0.0,1,1.0,100,0,0\n0.5,1,0.9,130,40,2\n1.0,2,nan,130,40,nan\n2.0,2,0.8,145,55.4,30\n2.1,2,0.8,145,55.4,12\n")
# a run still going, read from its .partial files: one blow done, a row of blow 2 cut short
going = os.path.join(work, "study", "b-going")
write(os.path.join(going, "scene.yaml"), SCENE)
write(os.path.join(going, "blows.csv.partial"), BLOWS + "1,10,0.05,0.05,1e6,0,0,0.4,14,30000,3,0.002,0.1,0\n")
write(os.path.join(going, "timeseries.csv.partial"), SERIES + "0.0,1,1.0,100,0,0\n0.4,1,0.95,100,0,0\n0.5,2,0.9,10")

p = subprocess.run([sys.executable, os.path.join(tools, "sensitivity_table.py"), "--blows", "1,2,5",
                    os.path.join(work, "study")], capture_output=True, text=True)
check(p.returncode == 0, f"sensitivity_table.py runs: {p.stderr}")
rows = [[c.strip() for c in line.strip("|").split("|")] for line in p.stdout.splitlines()[2:]]
check(len(rows) == 2, f"one row per run: {p.stdout}")
if len(rows) == 2:
    # run, blows, crater after 1, 2, 5, breaks, particles, injected, sibling overlap, residual, cut
    check(rows[0] == ["a-run", "2", "0.123", "0.200", "-", "15", "145", "55", "0.040", "0.20 %", "2"],
          f"the finished run's cells: {rows[0]}")
    check(rows[1] == ["b-going", "1", "0.050", "-", "-", "0", "100", "0", "0.000", "0.01 %", "none"],
          f"the partial run's cells (the row cut short left out): {rows[1]}")
p = subprocess.run([sys.executable, os.path.join(tools, "sensitivity_table.py"), os.path.join(work, "nowhere")],
                   capture_output=True, text=True)
check(p.returncode == 2 and "not a folder" in p.stderr, f"a missing folder is a usage error: {p.returncode} {p.stderr}")

# tilt_table: per blow the largest tilt and the last, the hammer's nan rows (lifted) left out
p = subprocess.run([sys.executable, os.path.join(tools, "tilt_table.py"), run], capture_output=True, text=True)
check(p.returncode == 0, f"tilt_table.py runs: {p.stderr}")
lines = [line for line in p.stdout.splitlines() if line.startswith("| 1 ") or line.startswith("| 2 ")]
check(lines == ["| 1 | 0.123 | 0.002 | 2.0 | 2.0 |", "| 2 | 0.200 | 0.050 | 30.0 | 12.0 |"],
      f"tilt_table.py's rows: {lines}")

finish("test_tools_tables")
