"""A run folder belongs to its run (issue: checkpoints tied to their run): --resume refuses a
scene.yaml edited since the run started, a checkpoint from another run, a partial output
shorter than the checkpoint records, a folder where the checkpoint should be; a second
writer is refused while the folder is locked; --resume of a finished run says so, and of one
stopped after renaming its outputs into place finishes it; a
settled-bed cache entry that is a folder is an error naming it, not an allocation of
9e18 bytes. Each refusal exits 2 and leaves the folder as it was."""
import fcntl
import os
import shutil
import struct

from cratertest import check, finish, run, scene, workdir

work = workdir("run-guard")
beds = os.path.join(work, "beds")
small = ["--no-render", "--quiet", "--beds", beds, "--set", "particles.count=300", "--set", "settle.max_time=0.3",
         "--set", "tamping.blows=1", "--set", "tamping.max_blow_time=0.05", "--set", "output.snapshots=false"]
stop = {"CRATER_TEST_STOP_AFTER_STEPS": "300"}


def interrupted(name, extra=()):
    """A run stopped after 300 steps of its blow: exit 1, a checkpoint and partial outputs."""
    d = os.path.join(work, name)
    shutil.rmtree(d, ignore_errors=True)
    r = run(["run", scene("tiny.yaml"), "-o", d] + small + list(extra), stop, check=False)
    check(r.returncode == 1 and os.path.exists(os.path.join(d, "checkpoint.state")),
          f"{name}: interrupted run leaves a checkpoint (rc {r.returncode}): {r.stderr.strip()}")
    return d


def listing(d):
    return sorted((f, os.path.getsize(os.path.join(d, f))) for f in os.listdir(d)
                  if os.path.isfile(os.path.join(d, f)))


def retag(path, edit):
    """Rewrites a checkpoint's tag (its first block) with edit(tag), the checksum made again:
    the state file's layout is "CRATERST", u32 version, blocks of u64 length + bytes, then the
    FNV-1a 64 of everything before it (engine/statefile.c)."""
    data = open(path, "rb").read()
    (n,) = struct.unpack_from("<Q", data, 12)
    tag = edit(data[20:20 + n].decode())
    body = data[:12] + struct.pack("<Q", len(tag)) + tag.encode() + data[20 + n:-8]
    h = 0xcbf29ce484222325
    for byte in body:
        h = ((h ^ byte) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    with open(path, "wb") as f:
        f.write(body + struct.pack("<Q", h))
    return tag


def refused(d, expect, what):
    before = listing(d)
    r = run(["run", "--resume", d, "--no-render", "--quiet"], check=False)
    check(r.returncode == 2 and expect in r.stderr, f"{what}: refused with exit 2 ({r.returncode}): {r.stderr.strip()}")
    check(listing(d) == before, f"{what}: the folder is left as it was")


a = interrupted("a")
b = interrupted("b", ["--set", "tamping.drop_height=3"])

# 1. scene.yaml edited between kill and --resume: the drop height would change half-way
path = os.path.join(a, "scene.yaml")
original = open(path).read()
check("drop_height: 2" in original, "scene.yaml holds the drop height 2")
with open(path, "w") as f:
    f.write(original.replace("drop_height: 2", "drop_height: 5", 1))
refused(a, "written for another scene", "edited scene.yaml")
# a comment added is not a change of the scene
with open(path, "w") as f:
    f.write("# a note\n" + original)
check(run(["check", path], check=False).returncode == 0, "scene.yaml with a note still loads")

# 2. another run's checkpoint (a different drop height) copied in
saved = os.path.join(work, "a-checkpoint.state")
shutil.copy(os.path.join(a, "checkpoint.state"), saved)
shutil.copy(os.path.join(b, "checkpoint.state"), os.path.join(a, "checkpoint.state"))
refused(a, "written for another scene", "foreign checkpoint")
# a settled bed is a state file but no checkpoint
bed = [f for f in os.listdir(beds) if f.endswith(".state")][0]
shutil.copy(os.path.join(beds, bed), os.path.join(a, "checkpoint.state"))
refused(a, "not the checkpoint of a run", "bed file as checkpoint")
shutil.copy(saved, os.path.join(a, "checkpoint.state"))

# 2b. the checkpoint says how its run progress is laid out: a layout this build does not know
# (as a newer crater would write) is refused by name, not read into the wrong fields
tag = open(saved, "rb").read()[20:400]
check(b"\nrun_progress: 1, " in tag and b"\ncrater: " in tag, f"the checkpoint's tag describes it: {tag[:120]!r}")
retag(os.path.join(a, "checkpoint.state"), lambda t: t.replace("run_progress: 1,", "run_progress: 2,"))
refused(a, "cannot read (version 1", "checkpoint of another run-progress version")
# a checkpoint of the builds before that line (the scene's line only) is still read: the
# resume of part 6 goes through one
legacy = retag(os.path.join(a, "checkpoint.state"),
               lambda t: "".join(line + "\n" for line in t.splitlines() if not line.startswith(("run_progress:", "crater:"))))
check(legacy.count("\n") == 2, f"legacy tag: {legacy!r}")
shutil.copy(os.path.join(a, "checkpoint.state"), saved)

# 3. a partial output cut short: resuming would pad it with NUL bytes
series = os.path.join(a, "timeseries.csv.partial")
full = open(series, "rb").read()
with open(series, "wb") as f:
    f.write(full[:100])
refused(a, "timeseries.csv.partial: only 100 bytes, but the checkpoint records", "truncated partial output")
with open(series, "wb") as f:
    f.write(full)

# 4. a folder where the checkpoint should be
os.rename(os.path.join(a, "checkpoint.state"), saved)
os.mkdir(os.path.join(a, "checkpoint.state"))
refused(a, "checkpoint.state: not a regular file", "folder as checkpoint")
os.rmdir(os.path.join(a, "checkpoint.state"))
os.rename(saved, os.path.join(a, "checkpoint.state"))

# 5. a second writer: the folder is locked (here by this test, as a running crater would)
fd = os.open(a, os.O_RDONLY)
fcntl.flock(fd, fcntl.LOCK_EX)
refused(a, "another crater run is writing this folder", "second writer on --resume")
r = run(["run", scene("tiny.yaml"), "-o", a, "--force"] + small, check=False)
check(r.returncode == 2 and "another crater run is writing" in r.stderr, f"second writer with --force refused: {r.stderr.strip()}")
check(os.path.exists(os.path.join(a, "checkpoint.state")), "--force did not wipe a locked folder")
os.close(fd)

# 6. everything restored (with the legacy tag of 2b): the resume goes through, and a second
# --resume says the run is done
r = run(["run", "--resume", a, "--no-render", "--quiet"], check=False)
check(r.returncode == 0, f"restored run resumes: {r.stderr.strip()}")
check(os.path.exists(os.path.join(a, "summary.json")), "resumed run finishes")
r = run(["run", "--resume", a, "--no-render", "--quiet"], check=False)
check(r.returncode == 2 and "the run is finished" in r.stderr, f"--resume of a finished run says so: {r.stderr.strip()}")

# 6b. a run stopped while it put its outputs in place, after the CSVs were renamed and before
#     summary.json (here its plots fail: a file stands where plots/ goes): it is not taken for
#     finished, and --resume takes the renamed files back and ends as an unstopped run does
late, whole = os.path.join(work, "late"), os.path.join(work, "whole")
for d in (late, whole):
    shutil.rmtree(d, ignore_errors=True)
os.makedirs(late)
open(os.path.join(late, "plots"), "w").close()
r = run(["run", scene("tiny.yaml"), "-o", late, "--force"] + small, check=False)
check(r.returncode == 1 and "plots failed" in r.stderr, f"a run whose plots fail exits 1: {r.stderr.strip()}")
check(not os.path.exists(os.path.join(late, "summary.json")), "... and writes no summary.json: it is not finished")
check(os.path.exists(os.path.join(late, "checkpoint.state")) and os.path.exists(os.path.join(late, "blows.csv")),
      "... its checkpoint stays, its CSVs were renamed into place")
os.remove(os.path.join(late, "plots"))
r = run(["run", "--resume", late, "--no-render", "--quiet"], check=False)
check(r.returncode == 0 and os.path.exists(os.path.join(late, "summary.json")), f"--resume finishes it: {r.stderr.strip()}")
run(["run", scene("tiny.yaml"), "-o", whole] + small)
for f in ["timeseries.csv", "blows.csv", "psd.csv", "profiles.csv"]:
    check(open(os.path.join(late, f), "rb").read() == open(os.path.join(whole, f), "rb").read(),
          f"the resumed run's {f} is the unstopped run's")

# 7. a folder where the cached bed should be: the bed is settled again and its save fails
#    naming the file, instead of the load asking for 9e18 bytes
for f in os.listdir(beds):
    os.remove(os.path.join(beds, f))
    os.mkdir(os.path.join(beds, f))
r = run(["run", scene("tiny.yaml"), "-o", os.path.join(work, "c")] + small, check=False)
check(r.returncode != 0 and bed in r.stderr and "out of memory" not in r.stderr,
      f"folder as bed file: an error naming it: {r.stderr.strip()}")
finish("test_run_guard")
