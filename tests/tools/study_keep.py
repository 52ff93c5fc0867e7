#!/usr/bin/env python3
"""Keeps a study's finished runs small enough to commit, and puts them back, so that a study
too long for one sitting can go on on another machine.

usage: study_keep.py save STUDY_DIR KEEP_DIR
       study_keep.py restore KEEP_DIR STUDY_DIR

save     copies the study folder's identity (study.yaml, base.yaml) and, of every finished run
         (one with summary.json), what the study's tables, plots and report read:
         scene.yaml, summary.json, blows.csv, psd.csv, profiles.csv and timeseries.csv
         (compressed, timeseries.csv.gz). Unfinished runs are left out: their checkpoints are
         the size of the bed, and they start again from the settled bed elsewhere.
restore  copies a kept study into STUDY_DIR (made if missing), timeseries.csv.gz unpacked, so
         that `crater study` with the same command skips the kept runs, runs the others and
         gathers them all. A file that is already there is left alone when it is the same
         and refused when it differs: nothing is overwritten.

A kept run is only worth gathering with runs made by the same build from the same settled
bed: `crater study` settles the bed again from the same scene, which gives the same bed to
the bit only with the same build: keep the commit it was built from beside the kept runs.
Exit status: 0 done, 1 a file differs or cannot be copied, 2 usage.
"""
import gzip
import os
import sys

IDENTITY = ("study.yaml", "base.yaml")
# summary.json marks a run finished, so it goes last: a save or restore cut short leaves an
# unfinished run, which the study runs again, never a finished one with files missing
RUN_FILES = ("scene.yaml", "blows.csv", "psd.csv", "profiles.csv")
SUMMARY = "summary.json"
SERIES = "timeseries.csv"


def fail(message, status=1):
    print("study_keep.py: " + message, file=sys.stderr)
    sys.exit(status)


def finished_runs(study):
    return sorted(d for d in os.listdir(study)
                  if os.path.isfile(os.path.join(study, d, "summary.json")))


def put(data, dst):
    """Writes data to dst through a temporary file; a dst already there must hold the same
    bytes (then nothing is written)."""
    if os.path.exists(dst):
        with open(dst, "rb") as f:
            if f.read() != data:
                fail("%s is already there and differs from what would go there; nothing overwritten" % dst)
        return
    os.makedirs(os.path.dirname(dst) or ".", exist_ok=True)
    with open(dst + ".tmp", "wb") as f:
        f.write(data)
    os.replace(dst + ".tmp", dst)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def copy_study(src, dst, series_from, series_to, transform):
    """The identity, then every finished run of src into dst: its files, its time series
    (series_from in src, transformed, series_to in dst), and its summary.json last."""
    if not os.path.isfile(os.path.join(src, "study.yaml")):
        fail("%s holds no crater study (no study.yaml)" % src)
    for name in IDENTITY:
        put(read(os.path.join(src, name)), os.path.join(dst, name))
    runs = finished_runs(src)
    for run in runs:
        for name in RUN_FILES:
            if os.path.exists(os.path.join(src, run, name)):
                put(read(os.path.join(src, run, name)), os.path.join(dst, run, name))
        if os.path.exists(os.path.join(src, run, series_from)):
            put(transform(read(os.path.join(src, run, series_from))), os.path.join(dst, run, series_to))
        put(read(os.path.join(src, run, SUMMARY)), os.path.join(dst, run, SUMMARY))
    return len(runs)


def save(study, keep):
    # mtime 0: the same series always packs to the same bytes, so saving again compares equal
    n = copy_study(study, keep, SERIES, SERIES + ".gz", lambda data: gzip.compress(data, mtime=0))
    print("kept %d finished run%s of %s in %s" % (n, "" if n == 1 else "s", study, keep))


def restore(keep, study):
    n = copy_study(keep, study, SERIES + ".gz", SERIES, gzip.decompress)
    print("restored %d finished run%s into %s" % (n, "" if n == 1 else "s", study))


def main(argv):
    if len(argv) >= 2 and argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0
    if len(argv) != 4 or argv[1] not in ("save", "restore"):
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        print(__doc__.strip().splitlines()[3], file=sys.stderr)
        return 2
    if not os.path.isdir(argv[2]):
        fail("%s: not a folder" % argv[2], 2)
    (save if argv[1] == "save" else restore)(argv[2], argv[3])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
