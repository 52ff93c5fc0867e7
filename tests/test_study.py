#!/usr/bin/env python3
"""The reduced study of CI (scenes/study-ci.yaml: ~800 grains, 2 heights x breakage on/off,
2 short blows, --no-render): interrupted and resumed, then checked file by file, then run
again to see that finished runs are skipped and nothing is written.

usage: test_study.py CRATER SCENES_DIR WORK_DIR"""
import csv
import os
import re
import shutil
import struct
import subprocess
import sys
import time
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cratertest  # noqa: E402

crater, scenes, work = sys.argv[1], sys.argv[2], sys.argv[3]
scene = os.path.join(scenes, "study-ci.yaml")
out = os.path.join(work, "study_ci")
VARY = ["--vary", "tamping.drop_height=1,2", "--vary", "breakage.enabled=true,false"]
HEIGHTS, BREAKAGE = ["1", "2"], ["true", "false"]
RUNS = [f"tamping.drop_height-{h}_breakage.enabled-{b}" for h in HEIGHTS for b in BREAKAGE]
failures = 0


def check(cond, what):
    global failures
    if not cond:
        failures += 1
        print("FAILED:", what, file=sys.stderr)
    return cond


def study(*extra, env=None):
    cmd = [crater, "study", scene, *VARY, "-j", "2", "--no-render", "-o", out, *extra]
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    return p.returncode, p.stderr, time.monotonic() - t0


def png_decodes(path):
    """A PNG reader's minimum: signature, chunk CRCs, IHDR, and IDAT inflating to exactly
    height rows of (1 + width * bytes per pixel) bytes."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return False
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])
        if zlib.crc32(kind + body) != crc:
            return False
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
        pos += 12 + n
    if not ihdr:
        return False
    w, h, depth, color, _, _, interlace = ihdr
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[color]
    if depth != 8 or interlace != 0:
        return True  # decodable in principle; only the common case is checked in full
    return len(zlib.decompress(idat)) == h * (1 + w * channels)


def snapshot(root):
    files = {}
    for d, _, names in os.walk(root):
        for n in names:
            p = os.path.join(d, n)
            st = os.stat(p)
            files[p] = (st.st_size, st.st_mtime_ns)
    return files


# ---- usage errors: exit 2, a message, nothing written
for args, needle in [
    ([scene], "nothing to vary"),
    ([scene, "--vary", "tamping.drop_heigth=1,2"], "drop_heigth"),
    ([scene, "--vary", "tamping.drop_height="], "no values"),
    ([scene, "--vary", "tamping.drop_height=1,,2"], "empty value"),
    ([scene, "--vary", "tamping.drop_height=1,2", "-j", "0"], "out of range"),
    ([scene, "--vary", "tamping.drop_height=1,2", "--bogus"], "unknown option"),
    ([scene, "--vary", "tamping.drop_height=1,1.0"], "same run"),
    ([scene, "--vary", "tamping.drop_height=1,2", "--set", "tamping.drop_height=3"], "both set"),
]:
    p = subprocess.run([crater, "study", *args, "-o", os.path.join(work, "study_usage")], capture_output=True, text=True)
    check(p.returncode == 2, f"exit 2 for {args} (got {p.returncode})")
    check(needle in p.stderr, f"'{needle}' in the message for {args}: {p.stderr.strip()}")
check(not os.path.exists(os.path.join(work, "study_usage", "study.yaml")), "usage errors write no study")
p = subprocess.run([crater, "study", "--help"], capture_output=True, text=True)
check(p.returncode == 0 and "--vary" in p.stdout, "crater study --help")

shutil.rmtree(out, ignore_errors=True)

# ---- 1: every run is stopped early (as if killed): exit 1, checkpoints left behind
env = dict(os.environ, CRATER_TEST_STOP_AFTER_STEPS="1500")
rc, err, _ = study(env=env)
check(rc == 1, f"an interrupted study exits 1 (got {rc}): {err}")
for run in RUNS:
    check(os.path.exists(os.path.join(out, run, "checkpoint.state")), f"{run} left a checkpoint")
    check(not os.path.exists(os.path.join(out, run, "summary.json")), f"{run} is not finished")
check(len([f for f in os.listdir(os.path.join(out, "beds")) if f.endswith(".state")]) == 1, "one settled bed for all runs")

# ---- 2: the same command resumes every run and gathers
rc, err, seconds = study()
check(rc == 0, f"the resumed study succeeds (got {rc}): {err}")
check(err.count("resuming") == len(RUNS), f"every run resumed: {err}")
check("preparing the settled bed" not in err, "no bed settled again when every run resumes")
print(f"resumed study: {seconds:.1f} s")

for run in RUNS:
    d = os.path.join(out, run)
    for f in ["scene.yaml", "timeseries.csv", "blows.csv", "psd.csv", "summary.json"]:
        check(os.path.exists(os.path.join(d, f)), f"{run}/{f}")
    check(not os.path.exists(os.path.join(d, "checkpoint.state")), f"{run}: checkpoint gone when finished")

# ---- study.csv is the union of the runs' blows.csv rows, with the varied keys in front
rows = list(csv.reader(open(os.path.join(out, "study.csv"))))
blows_header = next(csv.reader(open(os.path.join(out, RUNS[0], "blows.csv"))))
check(rows[0] == ["tamping.drop_height", "breakage.enabled"] + blows_header, f"study.csv header: {rows[0]}")
expected = []
for h in HEIGHTS:
    for b in BREAKAGE:
        run_rows = list(csv.reader(open(os.path.join(out, f"tamping.drop_height-{h}_breakage.enabled-{b}", "blows.csv"))))[1:]
        check(len(run_rows) == 2, f"2 blows in H={h} breakage={b}")
        expected += [[h, b] + r for r in run_rows]
check(sorted(rows[1:]) == sorted(expected), "study.csv rows = union of the blows.csv rows with their key columns")
check(rows[1:] == expected, "study.csv in run order")

# ---- Br fits: one row per run, no crash on Br = 0
fits = list(csv.DictReader(open(os.path.join(out, "br_fit.csv"))))
check(sorted(f["run"] for f in fits) == sorted(RUNS), "br_fit.csv has every run")
check(list(fits[0].keys())[:3] == ["tamping.drop_height", "breakage.enabled", "run"], "br_fit.csv: varied keys first")
for f in fits:
    for k in ["a", "b", "r2"]:
        float(f[k])  # numbers or nan, never empty text

# ---- every figure, PNG and SVG
# two drop heights: the impact stress and the hammer's displacement per height too
stems = ["hammer_displacement", "crater_depth", "peak_stress", "br", "impact_stress_0", "impact_stress_1",
         "hammer_displacement_0", "hammer_displacement_1"]
per_run = ["hammer_displacement", "impact_stress", "crater_depth", "br"]
plots = [os.path.join(out, "plots", s) for s in stems]
plots += [os.path.join(out, "plots", run, s) for run in RUNS for s in per_run]
psd_rows = sum(len(open(os.path.join(out, run, "psd.csv")).read().splitlines()) - 1 for run in RUNS)
for stem in plots:
    png, svg = stem + ".png", stem + ".svg"
    if check(os.path.exists(png) and os.path.exists(svg), f"{stem}.png/.svg exist"):
        check(os.path.getsize(png) > 5000, f"{png} is not trivial ({os.path.getsize(png)} bytes)")
        check(os.path.getsize(svg) > 2000, f"{svg} is not trivial ({os.path.getsize(svg)} bytes)")
        check(png_decodes(png), f"{png} decodes")
        check("<svg" in open(svg).read(), f"{svg} is SVG")
p = subprocess.run([crater, "imgdiff", plots[0] + ".png", plots[0] + ".png"], capture_output=True, text=True)
check(p.returncode == 0, f"crater imgdiff reads the PNG: {p.stderr}")
for run in RUNS:
    has_psd = len(open(os.path.join(out, run, "psd.csv")).read().splitlines()) > 1
    check(os.path.exists(os.path.join(out, "plots", run, "psd.png")) == has_psd, f"{run}: PSD figure exactly when psd.csv has rows")
    check(os.path.exists(os.path.join(out, "plots", run, "br_fit.csv")), f"{run}: its br_fit.csv")

# ---- the report
html = open(os.path.join(out, "report.html")).read()
check(html.startswith("<!DOCTYPE html>") and html.rstrip().endswith("</html>"), "report.html is a whole page")
for s in stems:
    check(f"plots/{s}.png" in html, f"report shows {s}")
for run in RUNS:
    check(run in html, f"report lists {run}")
# the trends' verdicts, worked out here from the runs' blows.csv: yes when every comparison
# holds, no when none does, partly otherwise (the labels alone are printed whatever the data)
def last_blow(h, b, column):
    with open(os.path.join(out, f"tamping.drop_height-{h}_breakage.enabled-{b}", "blows.csv")) as f:
        return float(list(csv.DictReader(f))[-1][column])


def verdict(results):
    return "yes" if all(results) else "no" if not any(results) else "partly"


broke = any(last_blow(h, "true", "n_broken") > 0 or last_blow(h, "true", "br") > 0 for h in HEIGHTS)


def concentrated(h):
    """the fragments' share of the mass within the hammer's radius of its axis against beyond
    twice that radius, in the breakage run's last snapshot (read here from the .vtp): at least
    ten times"""
    d = os.path.join(out, f"tamping.drop_height-{h}_breakage.enabled-true", "snapshots")
    last = re.findall(r'part="0" file="([^"]+)"', open(os.path.join(d, "snapshots.pvd")).read())[-1]
    a = cratertest.read_vtp(os.path.join(d, last))
    R, (ax, ay) = a["hammer_diameter"][0] / 2, a["hammer_axis_xy"]
    mass = {(w, f): 0.0 for w in (0, 1) for f in (0, 1)}
    for k, r in enumerate(a["radius"]):
        x, y = a["Points"][3 * k] - ax, a["Points"][3 * k + 1] - ay
        dist = (x * x + y * y) ** 0.5
        where = 0 if dist < R else 1 if dist > 2 * R else None
        if where is None:
            continue
        mass[where, 0] += r ** 3
        mass[where, 1] += r ** 3 if a["generation"][k] > 0 else 0.0
    under, beyond = (mass[w, 1] / mass[w, 0] if mass[w, 0] else 0.0 for w in (0, 1))
    return under > 0 and under >= 10 * beyond


def spread(b):
    return abs(last_blow("2", b, "crater_depth") - last_blow("1", b, "crater_depth"))
expected_trends = {
    "Crater depth grows with drop height":
        verdict([last_blow("2", b, "crater_depth") > last_blow("1", b, "crater_depth") for b in BREAKAGE]),
    "Breakage reduces the crater depth":
        verdict([last_blow(h, "true", "crater_depth") < last_blow(h, "false", "crater_depth") for h in HEIGHTS])
        if broke else "not measurable",
    "Breakage narrows the crater depth's spread across drop heights": verdict([spread("true") < spread("false")]),
    "Breakage concentrates under the impact point":
        verdict([concentrated(h) for h in HEIGHTS]) if broke else "not measurable",
}
for claim, want in expected_trends.items():
    row = re.search(r"<tr><td>" + re.escape(claim) + r'</td><td class="[a-z]+">([a-z ]+)</td>', html)
    check(row is not None and row.group(1) == want,
          f"trend '{claim}': the report says {row.group(1) if row else 'nothing'}, the runs' numbers say {want}")
check("particle" in html.lower() and "Wall time" in html, "wall times and particle-steps/s in the report")

# ---- 3: once more: nothing to do, not a byte written
before = snapshot(out)
rc, err, seconds = study()
check(rc == 0, f"re-running a finished study succeeds: {err}")
check("up to date" in err, f"says there is nothing to do: {err}")
print(f"re-running a finished study: {seconds:.1f} s")  # reported, not asserted: shared cores
check(snapshot(out) == before, "re-running a finished study writes nothing")

# ---- 4: another study in the same folder is refused
p = subprocess.run([crater, "study", scene, "--vary", "tamping.drop_height=1,3", "-o", out, "--no-render"],
                   capture_output=True, text=True)
check(p.returncode == 2 and "another study" in p.stderr and "study.yaml varies other keys" in p.stderr,
      f"another study refused: {p.returncode} {p.stderr}")
# the same --vary with another --set: the message names the kept scene's first line that differs
p = subprocess.run([crater, "study", scene, *VARY, "--set", "tamping.blows=3", "-o", out, "--no-render"],
                   capture_output=True, text=True)
base_lines = open(os.path.join(out, "base.yaml")).read().split("\n")
blows_line = next(k + 1 for k, line in enumerate(base_lines) if line.startswith("  blows:"))
check(p.returncode == 2 and f"base.yaml, line {blows_line}, holds \"  blows: 2\" where this study's scene has "
      f"\"  blows: 3\"" in p.stderr, f"another --set refused, naming base.yaml line {blows_line}: {p.returncode} {p.stderr}")
check(snapshot(out) == before, "a refused study writes nothing")

# ---- 5: a study in sittings (tests/tools/study_keep.py): the finished runs kept small, all but
# one put back in a new folder (as on another machine, the last run unfinished there), and the
# same command runs that one and gathers the same tables
keep_tool = os.path.join(os.path.dirname(os.path.abspath(__file__)), "tools", "study_keep.py")
keep, elsewhere = os.path.join(work, "study_ci_kept"), os.path.join(work, "study_ci_elsewhere")
for d in (keep, elsewhere):
    shutil.rmtree(d, ignore_errors=True)
p = subprocess.run([sys.executable, keep_tool, "save", out, keep], capture_output=True, text=True)
check(p.returncode == 0 and f"kept {len(RUNS)} finished runs" in p.stdout, f"study_keep save: {p.stdout}{p.stderr}")
kept_files = {os.path.relpath(os.path.join(d, f), keep) for d, _, fs in os.walk(keep) for f in fs}
check(os.path.join(RUNS[0], "timeseries.csv.gz") in kept_files and
      not any(f.endswith(".state") or "frames" in f for f in kept_files), f"kept: the small files only: {sorted(kept_files)}")
shutil.rmtree(os.path.join(keep, RUNS[-1]))
p = subprocess.run([sys.executable, keep_tool, "restore", keep, elsewhere], capture_output=True, text=True)
check(p.returncode == 0 and f"restored {len(RUNS) - 1} finished runs" in p.stdout, f"study_keep restore: {p.stdout}{p.stderr}")
# the scene named by another path (relative here, absolute above), as on another machine:
# still the same study
saved_out, saved_scene, out = out, scene, elsewhere
scene = os.path.relpath(scene)
base_before = open(os.path.join(elsewhere, "base.yaml"), "rb").read()
rc, err, _ = study()
out, scene = saved_out, saved_scene
check(open(os.path.join(elsewhere, "base.yaml"), "rb").read() == base_before,
      "the same study from another path keeps its base.yaml")
check(rc == 0, f"the study goes on from the kept runs (got {rc}): {err}")
check(err.count("started") == 1 and RUNS[-1] in err, f"only the run that was not kept runs again: {err}")
def bytes_of(path):
    return open(path, "rb").read() if os.path.exists(path) else None


for name in ("study.csv", "br_fit.csv"):
    check(bytes_of(os.path.join(elsewhere, name)) == bytes_of(os.path.join(out, name)) is not None,
          f"{name} gathered from kept runs is the one of the study run in one go")
# nothing is overwritten: a kept file that differs from the study's is refused, and left as it was
blows = os.path.join(keep, RUNS[0], "blows.csv")
with open(blows, "a") as f:
    f.write("changed\n")
p = subprocess.run([sys.executable, keep_tool, "save", out, keep], capture_output=True, text=True)
check(p.returncode == 1 and "differs" in p.stderr and open(blows).read().endswith("changed\n"),
      f"study_keep refuses to overwrite a kept file that differs: {p.returncode} {p.stderr}")

print(f"test_study: {'FAILED' if failures else 'ok'} ({failures} failures)")
sys.exit(1 if failures else 0)
