"""Determinism at the command line (docs/model.md §13): the same scene at 1 and 2 threads gives
byte-identical CSVs and snapshots, and the 2-thread run really split its force stage between
the threads at every step; a run killed with SIGKILL and resumed gives the same bytes as a run
that was never interrupted, and the checkpoint it resumed from is read here to make sure it
was taken in the middle of a blow (with breakage: with fragments' reference overlaps still
relaxing); the settled bed is reused by a second run; a settling killed part-way goes on from its
last save and gives the same bytes. With "multirate" as third argument: the breakage checks
with multi-rate stepping (time.levels 3, the fragments a level finer than the bed), the
checkpoint resumed from holding kicks (a version-5 state file), and two threads asked for where
the runtime gives one."""
import filecmp
import json
import os
import signal
import subprocess
import time

import sys


from cratertest import CRATER, check, finish, new_versions, read_checkpoint, run, scene, workdir

# "breakage" as third argument: the same checks with fragments appearing during the blows;
# "multirate": with breakage, at time.levels 3
mode = sys.argv[3] if len(sys.argv) > 3 else ""
with_breakage = mode in ("breakage", "multirate")
multirate = mode == "multirate"
work = workdir({"breakage": "breakage-determinism", "multirate": "multirate-determinism"}.get(mode, "tamping-determinism"))
beds = os.path.join(work, "beds")
# a small grain makes two threads share the work even on this small bed
env = {"CRATER_THREAD_GRAIN": "64"}
common = ["--no-render", "--quiet", "--beds", beds, "--set", "tamping.blows=2", "--set", "tamping.max_blow_time=0.3",
          "--set", "output.snapshot_every=0.05"]
if with_breakage:
    # one generation of fragments (min_diameter 0.05: only the original 0.08 m grains can break)
    # keeps the test short: every generation halves the time step
    common += ["--set", "breakage.enabled=true", "--set", "breakage.relax_time=0.05", "--set", "tamping.drop_height=4",
               "--set", "tamping.max_blow_time=0.12", "--set", "breakage.min_diameter=0.05"]
if multirate:
    # walls as soft as the grains, so that the bed's step is the grains' own (4.5 times the
    # walls' 1e8 N/m one) and the fragments step a level finer, at their own
    common += ["--set", "time.levels=3", "--set", "container.kn=5e6", "--set", "container.ks=5e6"]

run(["run", scene("tiny.yaml"), "-o", os.path.join(work, "t1"), "--threads", "1"] + common, env)
run(["run", scene("tiny.yaml"), "-o", os.path.join(work, "t2"), "--threads", "2"] + common, env)
with open(os.path.join(work, "t2", "summary.json")) as f:
    summary2 = json.load(f)
with open(os.path.join(work, "t1", "summary.json")) as f:
    summary1 = json.load(f)
check(summary2["bed_reused"] is True, "the second run reuses the settled bed")
check(summary2["threads"] == 2 and summary2["profile_seconds"]["split_steps"] == summary2["steps"] > 0,
      f"2 threads split the force stage at every one of the {summary2['steps']} steps "
      f"({summary2['profile_seconds']['split_steps']})")
check(summary1["profile_seconds"]["split_steps"] == 0, "1 thread never splits it")
for name in ["timeseries.csv", "blows.csv", "psd.csv", "scene.yaml"]:
    check(filecmp.cmp(os.path.join(work, "t1", name), os.path.join(work, "t2", name), shallow=False),
          f"{name}: 1 and 2 threads byte-identical")
snaps = sorted(os.listdir(os.path.join(work, "t1", "snapshots")))
check(len(snaps) > 5, f"{len(snaps)} snapshot files")
check(all(filecmp.cmp(os.path.join(work, "t1", "snapshots", s), os.path.join(work, "t2", "snapshots", s), shallow=False)
          for s in snaps), "snapshots byte-identical at 1 and 2 threads")

if multirate:
    # two threads asked for and one given (OMP_THREAD_LIMIT): the stages that join per-thread
    # work must join what the threads the runtime gave did (the fine lists once summed the
    # counts of threads it had not given, and the blow blew up)
    run(["run", scene("tiny.yaml"), "-o", os.path.join(work, "limited"), "--threads", "2"] + common,
        dict(env, OMP_THREAD_LIMIT="1"))
    for name in ["timeseries.csv", "blows.csv", "psd.csv"]:
        check(filecmp.cmp(os.path.join(work, "t1", name), os.path.join(work, "limited", name), shallow=False),
              f"{name}: two threads asked for and one given, byte-identical to one thread")

# kill part-way, resume, compare with the uninterrupted run t2
killed = os.path.join(work, "killed")
p = subprocess.Popen([CRATER, "run", scene("tiny.yaml"), "-o", killed, "--threads", "2", "--checkpoint-every", "0.3"] + common,
                     env=dict(os.environ, **env), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
checkpoint = os.path.join(killed, "checkpoint.state")
seen = None
# Stop the run (SIGSTOP) at each new checkpoint and read it: once it was taken inside a blow
# (with breakage: while fragments relax), kill the run there. A stopped process writes
# nothing, and a checkpoint is renamed into place whole, so what is read is what --resume reads.
for _ in new_versions(checkpoint, p, 300):
    p.send_signal(signal.SIGSTOP)
    seen = read_checkpoint(checkpoint)
    if seen and seen["phase"] == 1 and (not with_breakage or seen["relaxing"] > 0):
        break
    p.send_signal(signal.SIGCONT)
was_running = p.poll() is None
p.send_signal(signal.SIGKILL)
p.wait()
print("resuming from", seen)
check(seen is not None and seen["phase"] == 1, f"the checkpoint resumed from was taken inside a blow: {seen}")
if with_breakage:
    check(seen is not None and seen["fragments"] > 0 and seen["relaxing"] > 0,
          f"... with fragments whose reference overlaps still relax: {seen}")
if multirate:
    check(seen is not None and seen["version"] == 5, f"... and multi-rate kicks to carry over (version 5): {seen}")
check(was_running, "the run was killed while still running")
check(not os.path.exists(os.path.join(killed, "timeseries.csv")), "a killed run leaves no complete-looking timeseries.csv")
check(not os.path.exists(os.path.join(killed, "summary.json")), "a killed run leaves no summary.json")
# make sure the sweep of a killed run's temporaries is exercised, whatever moment the kill hit
with open(os.path.join(killed, "snapshots", "snapshot_000099.vtp.tmp.12345"), "w") as f:
    f.write("half-written")
r = run(["run", "--resume", killed, "--threads", "1", "--no-render", "--quiet"], env, check=False)
check(r.returncode == 0, "crater run --resume succeeds: " + r.stderr.strip())
for name in ["timeseries.csv", "blows.csv", "psd.csv"]:
    a, b = os.path.join(work, "t2", name), os.path.join(killed, name)
    check(os.path.exists(b) and filecmp.cmp(a, b, shallow=False), f"{name}: resumed run byte-identical to the uninterrupted one")
snaps_k = sorted(os.listdir(os.path.join(killed, "snapshots")))
check(snaps_k == snaps and all(filecmp.cmp(os.path.join(work, "t2", "snapshots", s), os.path.join(killed, "snapshots", s),
                                           shallow=False) for s in snaps), "snapshots of the resumed run byte-identical")

if not with_breakage:
    # settling killed part-way: a later run settles on from its last save (docs/model.md §6)
    # and gives the same bytes as t1, whose bed settled in one go
    beds_k = os.path.join(work, "beds-killed")
    p = subprocess.Popen([CRATER, "run", scene("tiny.yaml"), "-o", os.path.join(work, "settle-killed"), "--threads", "1",
                          "--checkpoint-every", "0.2"] + common[:2] + ["--beds", beds_k] + common[4:],
                         env=dict(os.environ, **env), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline, partial = time.time() + 300, []
    while time.time() < deadline and p.poll() is None and not partial:
        time.sleep(0.02)
        partial = [f for f in os.listdir(beds_k) if f.endswith(".settling")] if os.path.isdir(beds_k) else []
    p.send_signal(signal.SIGKILL)
    p.wait()
    check(len(partial) == 1 and not any(f.endswith(".state") for f in os.listdir(beds_k)),
          f"killed while settling, with its progress saved: {os.listdir(beds_k) if os.path.isdir(beds_k) else None}")
    again = os.path.join(work, "settle-resumed")
    run(["run", scene("tiny.yaml"), "-o", again, "--threads", "1"] + common[:2] + ["--beds", beds_k] + common[4:], env)
    check(not any(f.endswith(".settling") for f in os.listdir(beds_k)), "the settled bed replaces its saved progress")
    for name in ["timeseries.csv", "blows.csv", "psd.csv"]:
        check(filecmp.cmp(os.path.join(work, "t1", name), os.path.join(again, name), shallow=False),
              f"{name}: after a settling resumed, byte-identical to a bed settled in one go")

# the guard: another scene into the same folder is refused with exit status 2
g = run(["run", scene("tiny.yaml"), "-o", os.path.join(work, "t1")] + common + ["--set", "tamping.drop_height=3"], check=False)
check(g.returncode == 2 and "another scene" in g.stderr, "refuses to overwrite another scene's results: " + g.stderr.strip())
g = run(["run", scene("tiny.yaml"), "-o", os.path.join(work, "t1")] + common, check=False)
check(g.returncode == 2 and "--force" in g.stderr, "refuses to overwrite the same scene's results without --force")
if with_breakage:
    import csv
    with open(os.path.join(work, "t1", "blows.csv")) as f:
        broken = [int(r["n_broken"]) for r in csv.DictReader(f)]
    check(sum(broken) > 10, f"grains broke during the blows: {broken}")
finish({"breakage": "test_breakage_determinism", "multirate": "test_multirate_determinism"}.get(mode, "test_tamping_determinism"))
