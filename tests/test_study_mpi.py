#!/usr/bin/env python3
"""A study over MPI against the same study on one host (tests/scenes/study-mpi.yaml: three
drop heights, a tiny bed): under mpirun -np 2 (-j 1: more runs than slots, handed out as
slots free up) and -np 3 (-j 2: more slots than runs, a rank left without work), then a
rank killed mid-study and the same command run again. Every run folder must be the one-host
study's byte for byte (summary.json: all but its wall-clock fields), and so must the bed,
study.csv, br_fit.csv and the figures; report.html too, but for its wall times.

usage: test_study_mpi.py CRATER SOURCE_DIR MPIEXEC NUMPROC_FLAG WORK_DIR"""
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


class t:
    """cratertest's checks, each returning what it checked"""
    @staticmethod
    def check(cond, what):
        cratertest.check(cond, what)
        return cond

    finish = staticmethod(cratertest.finish)

crater, source, mpiexec, numproc_flag, work = sys.argv[1:6]
scene = os.path.join(source, "tests", "scenes", "study-mpi.yaml")
out = os.path.join(work, "study_mpi")
ref = os.path.join(work, "study_mpi_one_host")
HEIGHTS = ["1", "2", "3"]
RUNS = [f"tamping.drop_height-{h}" for h in HEIGHTS]
STUDY = [crater, "study", scene, "--vary", "tamping.drop_height=" + ",".join(HEIGHTS), "--threads", "1", "--no-render",
         "-o", out]
# OpenMPI refuses to start as root unless told (the variables its mpirun documents)
ENV = dict(os.environ)
if os.geteuid() == 0:
    ENV.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
# summary.json's clock readings: wall seconds, and the rates and stage times made of them
WALL_CLOCK = {"wall_seconds", "particle_steps_per_s"}
WALL_CLOCK_PROFILE = {"neighbor", "relax", "forces", "hammer", "integrate", "breakage", "outputs"}
# what a resumed run's summary.json tells of its last process only, with or without MPI
# (crater run --resume: the bed was not loaded, and the profile counts from the checkpoint)
RESUMED_PROCESS = {"bed", "bed_reused", "profile_seconds"}


def mpirun(ranks, *args):
    return [mpiexec, "--oversubscribe", numproc_flag, str(ranks), *args]


def study(cmd):
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, env=ENV)
    return p.returncode, p.stdout, p.stderr, time.monotonic() - t0


def files_below(root):
    found = set()
    for d, _, names in os.walk(root):
        for n in names:
            found.add(os.path.relpath(os.path.join(d, n), root))
    return found


def without_clock(path, resumed):
    with open(path) as f:
        summary = json.load(f)
    for key in WALL_CLOCK | (RESUMED_PROCESS if resumed else set()):
        summary.pop(key, None)
    for key in WALL_CLOCK_PROFILE:
        summary.get("profile_seconds", {}).pop(key, None)
    return summary


def masked_report(path):
    """report.html without what a clock says (each run's wall times and particle-steps/s) and
    without the runs at a time of the command it quotes (-j N)"""
    html = open(path).read()
    html = re.sub(r'<td class="num">[^<]* / [^<]* / [^<]* / [^<]*</td><td class="num">[^<]*</td>', "<td>clock</td>", html)
    return re.sub(r"(<p>Made with: <code>[^<]*) -j \d+", r"\1 -j N", html)


def same_as_one_host(what, report=True, resumed=()):
    """every run folder, the bed, study.csv, br_fit.csv and plots/ against the one-host study"""
    compared = 0
    for part in RUNS + ["beds", "plots"]:
        a, b = files_below(os.path.join(ref, part)), files_below(os.path.join(out, part))
        t.check(a == b, f"{what}: {part}/ holds the same files (only one-host: {sorted(a - b)}, only here: {sorted(b - a)})")
        for f in sorted(a & b):
            pa, pb = os.path.join(ref, part, f), os.path.join(out, part, f)
            if os.path.basename(f) == "summary.json":
                same = without_clock(pa, part in resumed) == without_clock(pb, part in resumed)
            else:
                same = filecmp.cmp(pa, pb, shallow=False)
            compared += 1
            if not same:
                t.check(False, f"{what}: {part}/{f} differs from the one-host study's")
    for f in ["study.csv", "br_fit.csv"]:
        t.check(filecmp.cmp(os.path.join(ref, f), os.path.join(out, f), shallow=False), f"{what}: {f} is the one-host study's")
    if report:
        t.check(masked_report(os.path.join(ref, "report.html")) == masked_report(os.path.join(out, "report.html")),
                f"{what}: report.html is the one-host study's but for its wall times")
    t.check(compared > 20, f"{what}: {compared} files compared byte for byte")


def ranks_that_ran(err):
    return sorted(set(int(r) for r in re.findall(r"(?:started|resuming) \S+ on rank (\d+)", err)))


def settled_once(what, err):
    beds = [f for f in os.listdir(os.path.join(out, "beds")) if f.endswith(".state")]
    t.check(len(beds) == 1, f"{what}: one settled bed ({beds})")
    t.check(err.count("preparing the settled bed") == 1, f"{what}: the bed settled once, by rank 0")


# ---- a process table read from /proc: pid -> (ppid, argv, environment, state)
def processes():
    table = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            argv = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")[:-1]
            env = open(f"/proc/{pid}/environ", "rb").read().split(b"\0")
            stat = open(f"/proc/{pid}/stat").read()
        except OSError:
            continue
        state, ppid = stat[stat.rindex(")") + 2:].split()[:2]
        table[int(pid)] = (int(ppid), [a.decode(errors="replace") for a in argv],
                           [e.decode(errors="replace") for e in env if e], state)
    return table


def alive(pid):
    p = processes().get(pid)
    return p is not None and p[3] != "Z"  # a zombie has stopped; its parent (init) may never reap it


shutil.rmtree(out, ignore_errors=True)
shutil.rmtree(ref, ignore_errors=True)
cpu0 = os.times()

# ---- the one-host study: the reference
rc, _, err, seconds = study(STUDY + ["-j", "2"])
if not t.check(rc == 0, f"the one-host study succeeds ({rc}): {err[-2000:]}"):
    t.finish("test_study_mpi")
print(f"one host, -j 2: {seconds:.1f} s")
os.rename(out, ref)

# ---- mpirun -np 2, one run at a time per rank: three runs on two slots
rc, _, err, seconds = study(mpirun(2, *STUDY, "-j", "1"))
print(f"mpirun -np 2 -j 1: {seconds:.1f} s")
t.check(rc == 0, f"mpirun -np 2: the study succeeds ({rc}): {err[-2000:]}")
t.check(ranks_that_ran(err) == [0, 1], f"mpirun -np 2: both ranks ran runs ({ranks_that_ran(err)})")
t.check(err.count("finished tamping") == len(RUNS), "mpirun -np 2: every run finished once")
settled_once("mpirun -np 2", err)
same_as_one_host("mpirun -np 2")
shutil.rmtree(out)

# ---- mpirun -np 3 with -j 2: six slots for three runs; the ranks without work must leave
rc, _, err, seconds = study(mpirun(3, *STUDY, "-j", "2"))
print(f"mpirun -np 3 -j 2: {seconds:.1f} s")
t.check(rc == 0, f"mpirun -np 3: the study succeeds ({rc}): {err[-2000:]}")
t.check(err.count("finished tamping") == len(RUNS), "mpirun -np 3: every run finished once")
settled_once("mpirun -np 3", err)
same_as_one_host("mpirun -np 3")
shutil.rmtree(out)

# ---- rank 1 killed (SIGKILL) once its run has a checkpoint, then the same command again
command = mpirun(2, *STUDY, "-j", "1")
job = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
rank1 = child = run_dir = None
deadline = time.monotonic() + 300
while time.monotonic() < deadline and job.poll() is None and run_dir is None:
    table = processes()
    for pid, (ppid, argv, env, _) in table.items():
        if argv[1:2] == ["study"] and out in argv and "OMPI_COMM_WORLD_RANK=1" in env:
            rank1 = pid
    for pid, (ppid, argv, env, _) in table.items():
        if rank1 and ppid == rank1 and argv[1:2] == ["run"]:
            folder = argv[argv.index("-o") + 1] if "-o" in argv else argv[argv.index("--resume") + 1]
            if os.path.exists(os.path.join(folder, "checkpoint.state")):
                child, run_dir, child_env = pid, folder, env
    time.sleep(0.02)
if not t.check(run_dir is not None, "rank 1 ran a run that wrote a checkpoint before the study ended"):
    job.kill()
    job.communicate()
    t.finish("test_study_mpi")
t.check(not [v for v in child_env if v.startswith(("OMPI_", "PMIX_", "PMI_"))],
        "a run is not a process of the MPI job: none of the launcher's variables in its environment")
os.kill(rank1, signal.SIGKILL)
_, err = job.communicate(timeout=120)
t.check(job.returncode != 0, f"mpirun fails when a rank is killed ({job.returncode})")
gone = time.monotonic() + 20
while alive(child) and time.monotonic() < gone:
    time.sleep(0.05)
t.check(not alive(child), "the killed rank's run has stopped")
left = [pid for pid, (_, argv, _, state) in processes().items() if state != "Z" and any(out in a for a in argv)]
t.check(not left, f"no process of the study is left running ({left})")
killed = os.path.basename(run_dir)
# an orphan would have run on to the end (OpenMPI signals the process groups of the ranks it
# still has, not the killed rank's); PR_SET_PDEATHSIG stopped it where it was
t.check(os.path.exists(os.path.join(run_dir, "checkpoint.state")) and not os.path.exists(os.path.join(run_dir, "summary.json")),
        f"{killed} stopped with its rank, unfinished and resumable, instead of running on as an orphan")

rc, _, err, seconds = study(command)
print(f"the same command again: {seconds:.1f} s")
t.check(rc == 0, f"the same command again finishes the study ({rc}): {err[-2000:]}")
t.check(f"resuming {killed} on rank" in err, f"the killed run resumed from its checkpoint: {err[-2000:]}")
resumed = re.findall(r"resuming (\S+) on rank", err)
same_as_one_host("killed and run again", report=False, resumed=resumed)  # its report says which finished earlier

# ---- usage errors and --help under mpirun: said once, by rank 0; exit status 2 and 0
rc, _, err, _ = study(mpirun(2, crater, "study", scene, "-o", out))
t.check(rc == 2, f"a usage error under mpirun exits 2 ({rc})")
t.check(err.count("nothing to vary") == 1, f"rank 0 alone says what is wrong: {err.strip()}")
rc, text, _, _ = study(mpirun(2, crater, "study", "--help"))
t.check(rc == 0 and text.count("usage: crater study") == 1 and "mpirun -np N" in text and "built with MPI" in text,
        "crater study --help under mpirun: once, with the MPI usage")

cpu = os.times()
print(f"CPU of the studies: {cpu.children_user - cpu0.children_user + cpu.children_system - cpu0.children_system:.1f} s")
shutil.rmtree(out, ignore_errors=True)
shutil.rmtree(ref, ignore_errors=True)
t.finish("test_study_mpi")
