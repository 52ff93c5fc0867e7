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
the bit only with the same build (summary.json's crater_version names it).
Exit status: 0 done, 1 a file differs or cannot be copied, 2 usage.
"""
import filecmp
import gzip
import os
import shutil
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


def put(src, dst, opener=None):
    """Copies src to dst (through opener, gzip.open say, to change its form on the way); a dst
    already there must hold the same bytes."""
    os.makedirs(os.path.dirname(dst), exist_ok=True)
    tmp = dst + ".tmp"
    if opener is None:
        shutil.copyfile(src, tmp)
    else:
        with opener(src) as fin, open(tmp, "wb") as fout:
            shutil.copyfileobj(fin, fout)
    if os.path.exists(dst):
        same = filecmp.cmp(tmp, dst, shallow=False)
        os.unlink(tmp)
        if not same:
            fail("%s is already there and differs from what would go there; nothing overwritten" % dst)
        return 0
    os.replace(tmp, dst)
    return 1


def save(study, keep):
    if not os.path.isfile(os.path.join(study, "study.yaml")):
        fail("%s holds no crater study (no study.yaml)" % study)
    for name in IDENTITY:
        put(os.path.join(study, name), os.path.join(keep, name))
    runs = finished_runs(study)
    for run in runs:
        for name in RUN_FILES:
            src = os.path.join(study, run, name)
            if os.path.exists(src):
                put(src, os.path.join(keep, run, name))
        series = os.path.join(study, run, SERIES)
        if os.path.exists(series):
            gz = os.path.join(keep, run, SERIES + ".gz")
            if not os.path.exists(gz):
                with open(series, "rb") as fin, gzip.GzipFile(gz + ".tmp", "wb", mtime=0) as fout:
                    shutil.copyfileobj(fin, fout)
                os.replace(gz + ".tmp", gz)
            else:
                with gzip.open(gz) as f:
                    if f.read() != open(series, "rb").read():
                        fail("%s is already there and differs; nothing overwritten" % gz)
        put(os.path.join(study, run, SUMMARY), os.path.join(keep, run, SUMMARY))
    print("kept %d finished run%s of %s in %s" % (len(runs), "" if len(runs) == 1 else "s", study, keep))


def restore(keep, study):
    if not os.path.isfile(os.path.join(keep, "study.yaml")):
        fail("%s holds no kept study (no study.yaml)" % keep)
    for name in IDENTITY:
        put(os.path.join(keep, name), os.path.join(study, name))
    runs = finished_runs(keep)
    for run in runs:
        for name in RUN_FILES:
            src = os.path.join(keep, run, name)
            if os.path.exists(src):
                put(src, os.path.join(study, run, name))
        gz = os.path.join(keep, run, SERIES + ".gz")
        if os.path.exists(gz):
            put(gz, os.path.join(study, run, SERIES), opener=gzip.open)
        put(os.path.join(keep, run, SUMMARY), os.path.join(study, run, SUMMARY))
    print("restored %d finished run%s into %s" % (len(runs), "" if len(runs) == 1 else "s", study))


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
