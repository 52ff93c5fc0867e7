#!/usr/bin/env python3
"""crater run under mpirun: one bed split over the ranks (src/split), rank 0 writing every
file. Two short blows on 4,000 grains (tests/scenes/run-mpi.yaml) run by one process, then by
mpirun -np 1 and 2, and resumed on 3, must write the same files byte for byte (summary.json:
all but its clock readings); -np 2 settles its own bed over the ranks, which must be one process's bed
byte for byte. Then a run under -np 2 has rank 1 killed (SIGKILL) once it has checkpointed
inside a blow, and --resume under -np 3 must finish it to the same bytes. Then a blow with
breakage (the whole bed gathered on every rank and broken as one process breaks it, then
split again) on 2 ranks against one process, and killed on 2 once fragments are in the bed,
resumed on 3; the same on 3 ranks with snapshots in pieces (output.pieces), which one after
the other must be one process's snapshots and draw the same pictures. Then multi-rate
stepping with breakage on 2 ranks (2 threads each) and 3, and killed on 2 with fragments in the
bed, resumed on 3: the same files as one process's.

usage: test_run_mpi.py CRATER SOURCE_DIR MPIEXEC WORK_DIR"""
import csv
import filecmp
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import cratertest


def check(cond, what):
    """cratertest's check, returning what it checked"""
    cratertest.check(cond, what)
    return cond


crater, source, mpiexec, work = sys.argv[1:5]
SCENE = os.path.join(source, "tests", "scenes", "run-mpi.yaml")
GRAINS = 4000
beds = os.path.join(work, "run_mpi_beds")
# two blows and the lift between them: the hammer placed twice on the split bed, the
# footprint watched while the bed comes to rest
COMMON = ["--no-render", "--quiet", "--beds", beds]


def ranges(total, ranks, block=1024):
    """each rank's range of grains as src/split cuts them (block-aligned, about equal)"""
    bounds = [0] + [min(total, (total * r // ranks + block // 2) // block * block) for r in range(1, ranks)] + [total]
    return [bounds[r + 1] - bounds[r] for r in range(ranks)]


# the premise: at 2 and 3 ranks every rank owns grains of this bed (the tiny scene's 800 would
# all be the last rank's), so grains, pairs and ghosts really cross between ranks
for ranks in (2, 3):
    check(min(ranges(GRAINS, ranks)) > 0, f"{ranks} ranks each own grains of the bed: {ranges(GRAINS, ranks)}")
ENV = dict(os.environ, OMP_NUM_THREADS="1")
if os.geteuid() == 0:  # OpenMPI refuses to start as root unless told (the variables its mpirun documents)
    ENV.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
# summary.json's clock readings, and the profile's counts, which begin when the process does
# (the reference settled the bed, the others load it: bed_reused)
CLOCK = {"wall_seconds", "particle_steps_per_s", "profile_seconds", "bed_reused"}
# what a resumed run's summary.json tells of its last process only (the bed was not loaded)
RESUMED = {"bed"}


def mpirun(ranks, *args):
    return [mpiexec, "--oversubscribe", "-np", str(ranks), crater, *args]


def run(cmd, env=None):
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, env=dict(ENV, **(env or {})))
    return p, time.monotonic() - t0


def files_below(root):
    return {os.path.relpath(os.path.join(d, n), root) for d, _, names in os.walk(root) for n in names}


def summary(path, resumed, threads=False):
    with open(path) as f:
        s = json.load(f)
    for key in CLOCK | (RESUMED if resumed else set()) | ({"threads"} if threads else set()):
        s.pop(key, None)
    return s


def same_as(ref, out, what, resumed=False, contacts=5, threads=False):
    """out's files against ref's; threads: summary.json's thread count may differ"""
    a, b = files_below(ref), files_below(out)
    check(a == b, f"{what}: the same files (only one process: {sorted(a - b)}, only here: {sorted(b - a)})")
    differ = [f for f in sorted(a & b) if not (summary(os.path.join(ref, f), resumed, threads) ==
                                              summary(os.path.join(out, f), resumed, threads)
                                              if f == "summary.json" else
                                              filecmp.cmp(os.path.join(ref, f), os.path.join(out, f), shallow=False))]
    check(not differ, f"{what}: {len(a & b)} files the same byte for byte as one process's (differ: {differ[:5]})")
    check(sum(f.startswith("snapshots/contacts_") for f in a) >= contacts and "blows.csv" in a,
          f"{what}: snapshots, contacts and blows compared")


# what a snapshot's FieldData holds: the step's, the same in every piece
STEP_FIELDS = {"TimeValue", "step", "time", "blow", "blows", "drop_height", "crater_depth", "br", "n_fragments",
               "container_diameter", "container_height", "hammer_present", "hammer_center", "hammer_quat",
               "hammer_diameter", "hammer_height", "hammer_rim", "hammer_axis_xy"}


def one_process(name, extra, what):
    """the one-process reference of a section: its folder, whether it ran, the first blow's breaks"""
    out = os.path.join(work, name)
    shutil.rmtree(out, ignore_errors=True)
    p, seconds = run([crater, "run", SCENE, "-o", out, "--threads", "1"] + COMMON + extra)
    print(f"one process, {what}: {seconds:.1f} s")
    if not check(p.returncode == 0, f"one process, {what}: the run succeeds ({p.returncode}): {p.stderr[-1500:]}"):
        return out, False, 0
    with open(os.path.join(out, "blows.csv")) as f:
        return out, True, int(list(csv.DictReader(f))[0]["n_broken"])


def same_pieces(ref, out, ranks):
    """a run with output.pieces against ref, the same run in one process with whole files:
    every other file the same bytes; each snapshot_N.vtp and contacts_N.vtp of ref is
    snapshot_N.pvtp (contacts_N.pvtp) listing one piece a rank, whose arrays one after the
    other are ref's (the cells' own numbering aside) and whose step fields are ref's; the
    .pvd lists the lists; crater render draws a step from the pieces as from the whole file"""
    snapshots = os.path.join("snapshots", "")
    whole = {f for f in files_below(ref) if f.startswith(snapshots) and re.fullmatch(r"(snapshot|contacts)_\d+\.vtp", f[10:])}
    a, b = files_below(ref) - whole, files_below(out)
    listed = {f[:-4] + ".pvtp" for f in whole} | {f"{f[:-4]}_{k}.vtp" for f in whole for k in range(ranks)}
    check(b == a | listed, f"pieces: the files of one process, each snapshot and contacts file as {ranks} pieces and "
          f"their list (missing: {sorted((a | listed) - b)[:4]}, extra: {sorted(b - (a | listed))[:4]})")
    same = [f for f in sorted(a & b) if f not in ("summary.json", "scene.yaml")
            and not filecmp.cmp(os.path.join(ref, f), os.path.join(out, f), shallow=False)]
    check(same == [os.path.join("snapshots", "snapshots.pvd")],
          f"pieces: every other file the same byte for byte, but the index (differ: {same[:5]})")
    scenes = [open(os.path.join(d, "scene.yaml")).read() for d in (ref, out)]
    key = re.compile(r"^  pieces: (true|false) *#", re.M)
    check([m.group(1) for s in scenes for m in key.finditer(s)] == ["false", "true"]
          and key.sub("", scenes[0]) == key.sub("", scenes[1]), "pieces: the resolved scene is one process's but for output.pieces")
    index = open(os.path.join(out, "snapshots", "snapshots.pvd")).read()
    ref_index = open(os.path.join(ref, "snapshots", "snapshots.pvd")).read()
    check(index == re.sub(r'file="((snapshot|contacts)_\d+)\.vtp"', r'file="\1.pvtp"', ref_index),
          "pieces: the .pvd is one process's with each snapshot's and contacts' list in place of the file")
    sizes, differ = set(), []
    for f in sorted(whole):
        expected = cratertest.read_vtp(os.path.join(ref, f))
        listing = open(os.path.join(out, f[:-4] + ".pvtp")).read()
        sources = re.findall(r'<Piece Source="([^"]+)"', listing)
        if sources != [f"{os.path.basename(f)[:-4]}_{k}.vtp" for k in range(ranks)] or "PPolyData" not in listing:
            differ.append(f + " (its list)")
            continue
        pieces = [cratertest.read_vtp(os.path.join(out, "snapshots", s)) for s in sources]
        if "radius" in expected:
            sizes.add(tuple(len(q["radius"]) for q in pieces))
        for name, values in expected.items():
            if name in ("connectivity", "offsets"):
                continue
            if name in STEP_FIELDS:
                same_field = all(q[name] == values for q in pieces)
            else:
                same_field = [v for q in pieces for v in q[name]] == values
            if not same_field:
                differ.append(f"{f}: {name}")
    check(not differ, f"pieces: {len(whole)} snapshot and contacts files are their pieces one after the other (differ: {differ[:5]})")
    check(sizes and all(min(t) > 0 for t in sizes),
          f"pieces: every rank's piece of every snapshot holds grains ({sorted(sizes)[:3]})")
    steps = sorted(int(f[19:25]) for f in whole if f.startswith(os.path.join("snapshots", "snapshot_")))
    step = str(steps[len(steps) // 2])
    pictures = []
    for d in (ref, out):
        picture = os.path.join(work, f"run_mpi_render_{len(pictures)}.png")
        p, _ = run([crater, "render", d, "--step", step, "-o", picture, "--force", "--quiet", "--chains", "on"])
        pictures.append(picture if p.returncode == 0 else None)
        check(p.returncode == 0, f"pieces: crater render --step {step} --chains on draws {d} ({p.returncode}): {p.stderr[-500:]}")
    if all(pictures):
        check(filecmp.cmp(*pictures, shallow=False), f"pieces: step {step} drawn from the pieces is the picture of the whole file")


def rank_pid(ranks, out_dir):
    """the pid of each rank of the crater run writing out_dir, from /proc"""
    found = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            argv = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
            env = open(f"/proc/{pid}/environ", "rb").read().split(b"\0")
        except OSError:
            continue
        if argv[:1] != [crater.encode()] or out_dir.encode() not in argv:
            continue
        for e in env:
            if e.startswith(b"OMPI_COMM_WORLD_RANK="):
                found[int(e.split(b"=")[1])] = int(pid)
    return found


shutil.rmtree(beds, ignore_errors=True)
ref = os.path.join(work, "run_mpi_one")
shutil.rmtree(ref, ignore_errors=True)
p, seconds = run([crater, "run", SCENE, "-o", ref, "--threads", "1"] + COMMON)
if not check(p.returncode == 0, f"one process: the run succeeds ({p.returncode}): {p.stderr[-1500:]}"):
    cratertest.finish("test_run_mpi")
print(f"one process (settling the bed too): {seconds:.1f} s")
with open(os.path.join(ref, "blows.csv")) as f:
    check(len(f.readlines()) == 3, "the reference run struck two blows")

# -np 2 settles its own bed, split (rank 0 writes it): the same bytes as one process's bed
own_beds = os.path.join(work, "run_mpi_own_beds")
# (3 ranks: the kill and resume below, which ends on 3, compares every file with one process)
for ranks in (1, 2):
    out = os.path.join(work, f"run_mpi_{ranks}")
    shutil.rmtree(out, ignore_errors=True)
    shutil.rmtree(own_beds, ignore_errors=True)
    settles = ranks == 2
    # (told that its host has 1 MB left, rank 0 warns before stepping that its gathers of the
    # whole bed would not fit: 4,000 grains take about 5.6 MB; one process does not gather)
    p, seconds = run(mpirun(ranks, "run", SCENE, "-o", out) + COMMON + (["--beds", own_beds] if settles else []),
                     env={"CRATER_MEMORY_AVAILABLE": "1000000"})
    print(f"mpirun -np {ranks}{' (settling the bed too)' if settles else ''}: {seconds:.1f} s")
    if check(p.returncode == 0, f"mpirun -np {ranks}: the run succeeds ({p.returncode}): {p.stderr[-1500:]}"):
        same_as(ref, out, f"mpirun -np {ranks}", resumed=settles)
    warned = p.stderr.count("rank 0 gathers the whole bed of 4000 grains at output steps")
    check(warned == (ranks > 1) and (ranks == 1 or ("about 5.6 MB more than it holds" in p.stderr and "has 1.0 MB left" in p.stderr)),
          f"mpirun -np {ranks}, 1 MB left: {'warned once' if ranks > 1 else 'no warning'} ({warned}): {p.stderr[-600:]}")
    if settles:
        mine = sorted(f for f in os.listdir(own_beds) if f.endswith(".state"))
        theirs = sorted(f for f in os.listdir(beds) if f.endswith(".state"))
        check(mine == theirs and all(filecmp.cmp(os.path.join(own_beds, f), os.path.join(beds, f), shallow=False) for f in mine),
              f"mpirun -np 2: the bed settled over the ranks is one process's, byte for byte ({mine})")
    shutil.rmtree(out, ignore_errors=True)
shutil.rmtree(own_beds, ignore_errors=True)

def kill_and_resume(what, ref, extra, fragments=False):
    """rank 1 of a run on 2 ranks killed (SIGKILL) once a checkpoint was taken inside a blow
    (with fragments, if asked), then --resume on 3 ranks: the same files as ref"""
    killed = os.path.join(work, "run_mpi_killed")
    shutil.rmtree(killed, ignore_errors=True)
    job = subprocess.Popen(mpirun(2, "run", SCENE, "-o", killed, "--checkpoint-every", "0.3") + COMMON + extra,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV)
    checkpoint = os.path.join(killed, "checkpoint.state")
    seen, pids = None, {}
    for _ in cratertest.new_versions(checkpoint, job, 600):
        seen = cratertest.read_checkpoint(checkpoint)
        pids = rank_pid(2, killed)
        if seen and seen["phase"] == 1 and (not fragments or seen["fragments"] > 0) and 1 in pids:
            os.kill(pids[1], signal.SIGKILL)
            break
    job.communicate(timeout=120)
    check(1 in pids and job.returncode != 0 and seen and seen["phase"] == 1 and (not fragments or seen["fragments"] > 0),
          f"{what}: rank 1 killed after a checkpoint inside a blow ({seen}); mpirun fails ({job.returncode})")
    check(not os.path.exists(os.path.join(killed, "summary.json")), f"{what}: the killed run is not finished")
    p, seconds = run(mpirun(3, "run", "--resume", killed, "--no-render", "--quiet"))
    print(f"{what}: mpirun -np 3 --resume: {seconds:.1f} s")
    if check(p.returncode == 0, f"{what}: mpirun -np 3 --resume finishes the killed run ({p.returncode}): {p.stderr[-1500:]}"):
        same_as(ref, killed, f"{what}: killed on 2 ranks, resumed on 3", resumed=True, contacts=2)
    shutil.rmtree(killed, ignore_errors=True)


# ---- rank 1 killed inside the blows, then --resume on three ranks
kill_and_resume("two blows", ref, [])

# ---- a blow with breakage: fragments made on the whole bed, split again
BREAKAGE = ["--set", "breakage.enabled=true", "--set", "tamping.blows=1", "--set", "tamping.max_blow_time=0.1"]


ref_b, ok, broken = one_process("run_mpi_breakage_one", BREAKAGE, "breakage")
if ok:
    check(broken > 20, f"one process, breakage: the blow broke {broken} grains")
    out = os.path.join(work, "run_mpi_breakage_2")
    shutil.rmtree(out, ignore_errors=True)
    p, seconds = run(mpirun(2, "run", SCENE, "-o", out) + COMMON + BREAKAGE)
    print(f"mpirun -np 2, breakage: {seconds:.1f} s")
    if check(p.returncode == 0, f"mpirun -np 2, breakage: the run succeeds ({p.returncode}): {p.stderr[-1500:]}"):
        same_as(ref_b, out, "mpirun -np 2, breakage", contacts=2)
    shutil.rmtree(out, ignore_errors=True)
    # and 3 ranks, from a checkpoint of 2 taken with fragments in the bed
    kill_and_resume("breakage", ref_b, BREAKAGE, fragments=True)
    # ---- snapshots in pieces on 3 ranks: each rank's grains and contacts, no gather
    out = os.path.join(work, "run_mpi_pieces")
    shutil.rmtree(out, ignore_errors=True)
    # (and told that its host has 6 MB left: rank 0's gather alone would fit, but with breakage
    # every rank gathers the whole bed, and the three on this host need 3 x 5.6 MB)
    p, seconds = run(mpirun(3, "run", SCENE, "-o", out, "--set", "output.pieces=true") + COMMON + BREAKAGE,
                     env={"CRATER_MEMORY_AVAILABLE": "6000000"})
    print(f"mpirun -np 3, breakage, snapshots in pieces: {seconds:.1f} s")
    if check(p.returncode == 0, f"pieces: the run succeeds ({p.returncode}): {p.stderr[-1500:]}"):
        same_pieces(ref_b, out, 3)
    check(p.stderr.count("every rank gathers the whole bed of 4000 grains when grains break") == 1
          and "the 3 rank(s) on one host need about 16.8 MB more" in p.stderr and "has 6.0 MB left" in p.stderr,
          f"pieces: with 6 MB left on the host, rank 0 warns once that three ranks' gathers would not fit: {p.stderr[-600:]}")
    shutil.rmtree(out, ignore_errors=True)
shutil.rmtree(ref_b, ignore_errors=True)

# ---- multi-rate stepping with breakage: the fragments sub-step at their own levels, their
# ghosts' kicks exchanged and the sub-steps' energy sums taken in the one-process order
MULTIRATE = BREAKAGE + ["--set", "time.levels=3"]
ref_m, ok, broken = one_process("run_mpi_multirate_one", MULTIRATE, "multi-rate with breakage")
if ok:
    with open(os.path.join(ref_m, "summary.json")) as f:
        dt = json.load(f)["dt"]
    with open(os.path.join(ref, "summary.json")) as f:
        dt_single = json.load(f)["dt"]
    # the premise: fragments were made, and the bed kept its step (single-rate, the fragments
    # would set it: a third-generation fragment's step is under half a grain's)
    check(broken > 20 and dt == dt_single, f"one process, multi-rate: {broken} grains broke, the step stayed the "
          f"bed's ({dt:.4g} s, single-rate without fragments {dt_single:.4g} s)")
    for ranks, threads in ((2, "2"), (3, "1")):
        out = os.path.join(work, f"run_mpi_multirate_{ranks}")
        shutil.rmtree(out, ignore_errors=True)
        p, seconds = run(mpirun(ranks, "run", SCENE, "-o", out) + COMMON + MULTIRATE, env={"OMP_NUM_THREADS": threads})
        print(f"mpirun -np {ranks}, multi-rate with breakage, {threads} thread(s) a rank: {seconds:.1f} s")
        if check(p.returncode == 0, f"mpirun -np {ranks}, multi-rate: the run succeeds ({p.returncode}): {p.stderr[-1500:]}"):
            same_as(ref_m, out, f"mpirun -np {ranks}, multi-rate with breakage", contacts=2, threads=threads != "1")
        shutil.rmtree(out, ignore_errors=True)
    kill_and_resume("multi-rate", ref_m, MULTIRATE, fragments=True)
shutil.rmtree(ref_m, ignore_errors=True)

cratertest.finish("test_run_mpi")
