"""Reading a run's CSV files, for the table scripts beside this file (tilt_table.py,
sensitivity_table.py)."""
import csv
import os


def rows_of(run_dir, name):
    """A run's CSV as dicts: the finished file, the .partial of a run still going, or (for
    timeseries.csv) the thinned copy a results folder keeps (timeseries_thin.csv). Rows cut
    short (a run still writing) are left out."""
    path = os.path.join(run_dir, name)
    if not os.path.exists(path):
        path += ".partial"
    if not os.path.exists(path):
        path = os.path.join(run_dir, name.replace(".csv", "_thin.csv"))
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [r for r in csv.DictReader(f) if None not in r.values() and "" not in r.values()]


def run_dirs(top):
    """top itself when it is a run folder, else its run folders in name order."""
    if os.path.exists(os.path.join(top, "scene.yaml")):
        return [top]
    return sorted(os.path.join(top, d) for d in os.listdir(top)
                  if os.path.exists(os.path.join(top, d, "scene.yaml")))
