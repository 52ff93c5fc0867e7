"""crater render: re-render saved snapshots without re-simulating.

Two tiny runs (one blow of 0.1 s on the 800-grain bed of scenes/tiny.yaml, the second reusing
the first one's settled bed):
  A: snapshots every 0.05 s, frames every 0.01 s (the scene's own cadence);
  B: a snapshot at every output step (output.snapshot_every = output.every), and output steps
     that thin out to every 0.03 s once the blow is 0.045 s past its release.
Checks: one numbering of output steps (snapshot_N.vtp is the output step of frame_N.png, its
`step` field says N, --step N draws it); --step N to a PNG of the right size (the default view
redraws the run's own frame N, another colour differs from it), the default file name and its
overwrite guard, --all (A: one movie frame per snapshot, in one colour range for the whole
movie: the widest of the frames' own ranges, worked out here from the files; B: the run's
frames), the usage errors (exit 2, with their messages), a runtime failure (exit 1) and --help.
B's output steps are the ones worked out by hand from its cadence: t = 0, 0.01, 0.02, 0.03,
0.04, then 0.06 and 0.09 (0.05, 0.07, 0.08 are not multiples of 0.03), and the end of the blow
at t = 0.1 (max_blow_time), its own output step 7; the end of the run is the same state and
writes nothing more.

usage: test_render_cmd.py CRATER SOURCE_DIR
"""
import os
import re
import shutil
import struct
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cratertest as ct  # noqa: E402

RUN_SETS = ["--set", "tamping.blows=1", "--set", "tamping.max_blow_time=0.1"]


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


def movie_frames(path):
    """(frames, fps) of the first video stream, counted by decoding"""
    p = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                        "-show_entries", "stream=nb_read_frames,r_frame_rate,width,height",
                        "-of", "default=noprint_wrappers=1", path], capture_output=True, text=True)
    info = dict(line.split("=", 1) for line in p.stdout.split() if "=" in line)
    num, _, den = info.get("r_frame_rate", "0/1").partition("/")
    return int(info.get("nb_read_frames", "-1")), float(num) / float(den or 1), \
        (int(info.get("width", 0)), int(info.get("height", 0)))


def same_image(a, b):
    """crater imgdiff with the golden tests' tolerance: True / False"""
    p = ct.run(["imgdiff", a, b, "--threshold", "12", "--tolerance", "0.003"], check=False)
    if p.returncode not in (0, 1):
        raise SystemExit(f"imgdiff {a} {b}: exit {p.returncode}: {p.stderr}")
    return p.returncode == 0


def snapshots(run_dir):
    return sorted(f for f in os.listdir(os.path.join(run_dir, "snapshots")) if f.startswith("snapshot_") and f.endswith(".vtp"))


def snapshot_steps(run_dir):
    return [int(f[len("snapshot_"):-len(".vtp")]) for f in snapshots(run_dir)]


def nice_ceil(x):
    """the renderer's automatic range end: the smallest of 1, 2, 2.5, 5 x 10^k >= x"""
    import math
    if not (x > 0) or math.isinf(x):
        return 1.0
    base = 10.0 ** math.floor(math.log10(x))
    for f in (1.0, 2.0, 2.5, 5.0, 10.0):
        if x / base <= f * (1 + 1e-12):
            return f * base
    return 10.0 * base


def auto_stress_range(path):
    """0 to the 99th percentile (the floor(0.99 (n - 1))-th smallest) of every grain's
    stress, rounded up: the automatic range of a frame with no cut"""
    values = sorted(ct.read_vtp(path)["stress"])
    return nice_ceil(values[int(0.99 * (len(values) - 1))])


def render(args, **kw):
    return ct.run(["render", "--quiet"] + args, check=False, **kw)


def main():
    tmp = ct.workdir("render-cmd")
    a_dir, b_dir = os.path.join(tmp, "a"), os.path.join(tmp, "b")
    for d in (a_dir, b_dir):
        shutil.rmtree(d, ignore_errors=True)
    beds = os.path.join(tmp, "beds")
    ct.run(["run", ct.scene("tiny.yaml"), *RUN_SETS, "-o", a_dir, "--beds", beds, "--quiet"])
    ct.run(["run", ct.scene("tiny.yaml"), *RUN_SETS, "--set", "output.snapshot_every=0.01",
            "--set", "output.impact_time=0.045", "--set", "output.settle_every=0.03",
            "-o", b_dir, "--beds", beds, "--quiet"])

    # ---- one numbering: snapshot N is output step N, its frame is frame N ----
    n_a = len(snapshots(a_dir))
    steps_a = snapshot_steps(a_dir)
    ct.check(n_a >= 3, f"run A saved {n_a} snapshots")
    ct.check(steps_a == [0, 5, 10], f"A: snapshots at output steps 0, 5, 10 (every 0.05 s of output steps every 0.01 s; the end of the blow is step 10's state): {steps_a}")
    for k in steps_a:
        field = ct.read_vtp(os.path.join(a_dir, "snapshots", "snapshot_%06d.vtp" % k)).get("step")
        ct.check(field == [k], f"A: snapshot_{k:06d}.vtp says step {k}: {field}")
    pvd = open(os.path.join(a_dir, "snapshots", "snapshots.pvd")).read()
    times = re.findall(r'timestep="([^"]+)"', pvd)
    listed = re.findall(r'timestep="([^"]+)" group="" part="(\d)" file="([^"]+)"', pvd)
    grains = [t for t, part, f in listed if part == "0"]
    ct.check(len(grains) == len(set(grains)) == n_a, f"A: the .pvd lists each snapshot once, no time twice: {grains}")
    want = [(t, part, f) for k, t in zip(steps_a, grains) for part, f in
            (("0", "snapshot_%06d.vtp" % k), ("1", "hammer_%06d.vtp" % k), ("2", "container.vtp"),
             ("3", "contacts_%06d.vtp" % k))]
    ct.check(listed == want, f"A: at each time the .pvd lists the grains, the hammer, the container and the contacts (parts 0-3): {listed}")
    ct.check(all(os.path.exists(os.path.join(a_dir, "snapshots", f)) for _, _, f in listed), "A: every file the .pvd lists exists")
    a_frames = sorted(os.listdir(os.path.join(a_dir, "frames")))
    ct.check(a_frames == ["frame_%06d.png" % k for k in range(11)], f"A: frames 0-10, one per output step: {a_frames}")

    # ---- --step ----
    frame0 = os.path.join(a_dir, "frames", "frame_000000.png")
    same = os.path.join(tmp, "same.png")
    x = os.path.join(tmp, "X.png")
    for f in (same, x):
        if os.path.exists(f):
            os.unlink(f)
    p = render([a_dir, "--step", "0", "-o", same])
    ct.check(p.returncode == 0 and os.path.exists(same), f"--step 0 -o same.png: exit {p.returncode} {p.stderr.strip()}")
    ct.check(os.path.exists(same) and same_image(same, frame0),
             "--step 0 with the scene's view redraws the run's frame 0")
    p = render([a_dir, "--step", "0", "--color", "stress", "--cut", "off", "-o", x])
    ct.check(p.returncode == 0, f"--step 0 --color stress --cut off -o X.png: exit {p.returncode} {p.stderr.strip()}")
    ct.check(png_size(x) == (320, 180), f"X.png is 320x180 (render.width/height): {png_size(x)}")
    ct.check(os.path.exists(x) and not same_image(x, frame0), "X.png (stress, no cut) differs from the generation frame")
    small = os.path.join(tmp, "small.png")
    frame5 = os.path.join(a_dir, "frames", "frame_000005.png")
    five = os.path.join(tmp, "five.png")
    p = render([a_dir, "--step", "5", "-o", five, "--force"])
    ct.check(p.returncode == 0 and same_image(five, frame5), "--step 5 redraws the run's frame 5")
    p = render([a_dir, "--step=5", "--size", "160x90", "--camera", ",40,3", "--show", "fragments",
                "--cut-angle", "45", "--range", "0,5000", "--no-overlay", "--fov", "20", "--target", "0,0,0.3", "--hammer", "off", "-o", small, "--force"])
    ct.check(p.returncode == 0 and png_size(small) == (160, 90), f"--size 160x90 and the other view flags: exit {p.returncode} {png_size(small)} {p.stderr.strip()}")

    # force chains from the run's contacts_5.vtp: a picture of its own, and without the file a
    # message that says what is missing
    chains = os.path.join(tmp, "chains.png")
    p = render([a_dir, "--step", "5", "--chains", "on", "-o", chains, "--force"])
    ct.check(p.returncode == 0 and os.path.exists(chains) and not same_image(chains, frame5),
             f"--step 5 --chains on draws a picture unlike frame 5: exit {p.returncode} {p.stderr.strip()}")
    contacts5 = os.path.join(a_dir, "snapshots", "contacts_000005.vtp")
    os.rename(contacts5, contacts5 + ".away")
    p = render([a_dir, "--step", "5", "--chains", "on", "-o", chains, "--force"])
    os.rename(contacts5 + ".away", contacts5)
    ct.check(p.returncode == 2 and "contacts_000005.vtp" in p.stderr and "--chains needs them" in p.stderr,
             f"--chains on without contacts_000005.vtp: exit 2 naming it: {p.returncode} {p.stderr.strip()}")

    default = os.path.join(a_dir, f"render_{steps_a[-1]}.png")
    if os.path.exists(default):
        os.unlink(default)
    p = render([a_dir])
    ct.check(p.returncode == 0 and os.path.exists(default), f"no --step: the last snapshot to DIR/render_{steps_a[-1]}.png")
    p = render([a_dir])
    ct.check(p.returncode == 2 and "exists" in p.stderr, f"an existing render_K.png is not overwritten: exit {p.returncode} {p.stderr.strip()}")
    p = render([a_dir, "-o", x])
    ct.check(p.returncode == 2 and "exists" in p.stderr, f"nor an existing -o FILE: exit {p.returncode}")
    p = render([a_dir, "--force"])
    ct.check(p.returncode == 0, "--force overwrites it")

    # ---- --all, sparse snapshots: one movie frame per snapshot ----
    frames_before = sorted(os.listdir(os.path.join(a_dir, "frames")))
    stamp = os.stat(frame0).st_mtime_ns
    p = render([a_dir, "--all", "--color", "stress"])
    ct.check(p.returncode == 0, f"A: --all: exit {p.returncode} {p.stderr.strip()}")
    frames, fps, size = movie_frames(os.path.join(a_dir, "movie.mp4"))
    ct.check(frames == n_a, f"A: movie.mp4 has one frame per snapshot ({frames} frames, {n_a} snapshots)")
    ct.check(size == (320, 180), f"A: movie is 320x180: {size}")
    ct.check(abs(fps - 6) < 1e-9, f"A: movie at 30 fps x 0.01 s / 0.05 s = 6 fps: {fps}")
    redrawn = sorted(os.listdir(os.path.join(a_dir, "snapshot_frames")))
    ct.check(len(redrawn) == n_a, f"A: {len(redrawn)} frames in snapshot_frames/")
    ct.check(sorted(os.listdir(os.path.join(a_dir, "frames"))) == frames_before and os.stat(frame0).st_mtime_ns == stamp,
             "A: the run's frames/ are left alone")
    ct.check(not any(f.endswith(".partial.mp4") for f in os.listdir(a_dir)), "A: no temporary movie left")

    # ---- --all: one colour range for the whole movie ----
    ranges = [auto_stress_range(os.path.join(a_dir, "snapshots", "snapshot_%06d.vtp" % k)) for k in steps_a]
    movie_max = max(ranges)
    ct.check(len(set(ranges)) > 1, f"A: the snapshots' own stress ranges differ: {ranges}")
    p = render([a_dir, "--all", "--color", "stress", "--cut", "off", "-o", os.path.join(tmp, "a_one.mp4"), "--force"])
    ct.check(p.returncode == 0, f"A: --all --cut off: exit {p.returncode} {p.stderr.strip()}")
    one_range = [os.path.join(tmp, "one_%d.png" % k) for k in range(n_a)]
    for k, f in enumerate(one_range):
        shutil.copy(os.path.join(a_dir, "snapshot_frames", "frame_%06d.png" % k), f)
    for k, step in enumerate(steps_a):
        fixed = os.path.join(tmp, "fixed_%d.png" % k)
        p = render([a_dir, "--step", str(step), "--color", "stress", "--cut", "off", "--range", f"0,{movie_max!r}", "-o", fixed, "--force"])
        ct.check(p.returncode == 0 and same_image(one_range[k], fixed),
                 f"A: --all frame {k} is drawn in 0..{movie_max:g} Pa, the widest of the frames' ranges")
    p = render([a_dir, "--all", "--color", "stress", "--cut", "off", "--range", "frame", "-o", os.path.join(tmp, "a_each.mp4"), "--force"])
    ct.check(p.returncode == 0, f"A: --all --range frame: exit {p.returncode} {p.stderr.strip()}")
    k_narrow = ranges.index(min(ranges))
    own = os.path.join(a_dir, "snapshot_frames", "frame_%06d.png" % k_narrow)
    ct.check(not same_image(own, one_range[k_narrow]), "A: --range frame gives a frame its own range again")

    # ---- --all, a snapshot at every output step: the run's frames again ----
    run_frames = sorted(os.listdir(os.path.join(b_dir, "frames")))
    ct.check(run_frames == ["frame_%06d.png" % k for k in range(8)],
             f"B: 8 output steps, frames numbered 0-7: {run_frames}")
    pvd = open(os.path.join(b_dir, "snapshots", "snapshots.pvd")).read()
    times = [float(t) for t in re.findall(r'timestep="([^"]+)" group="" part="0"', pvd)]
    at_steps = [round(t / 0.01) for t in times if t < 0.0995]
    ct.check(at_steps == [0, 1, 2, 3, 4, 6, 9],
             f"B: output steps at t/0.01 = 0-4, 6, 9 (settling cadence after 0.045 s): {at_steps} from {times}")
    n_b = len(snapshots(b_dir))
    orig_frames, orig_fps, _ = movie_frames(os.path.join(b_dir, "movie.mp4"))
    ct.check(snapshot_steps(b_dir) == list(range(8)), f"B: a snapshot at each of the 8 output steps: {snapshot_steps(b_dir)}")
    ct.check(len(times) == len(set(times)) == n_b, f"B: no time twice in the .pvd: {times}")
    last = os.path.join(b_dir, "frames", run_frames[-1])
    keep = os.path.join(tmp, "b_last_generation.png")
    shutil.copy(last, keep)
    p = render([b_dir, "--all", "--color", "speed"])
    ct.check(p.returncode == 0, f"B: --all: exit {p.returncode} {p.stderr.strip()}")
    frames, fps, _ = movie_frames(os.path.join(b_dir, "movie.mp4"))
    ct.check(frames == len(run_frames) == orig_frames and fps == orig_fps,
             f"B: movie.mp4 has the run's {orig_frames} frames at {orig_fps} fps: {frames} at {fps}")
    ct.check(sorted(os.listdir(os.path.join(b_dir, "frames"))) == run_frames, "B: the same frame files")
    ct.check(not same_image(last, keep), "B: the frames are redrawn (speed colours)")
    p = render([b_dir, "--all", "--color", "generation", "-o", os.path.join(tmp, "b.mp4"), "--force"])
    ct.check(p.returncode == 0 and same_image(last, keep), "B: --all with the run's view gives back its frames")

    # ---- usage errors: exit 2 with a message ----
    empty = os.path.join(tmp, "empty")
    os.makedirs(empty, exist_ok=True)
    no_snaps = os.path.join(tmp, "no_snaps")
    os.makedirs(no_snaps, exist_ok=True)
    shutil.copy(os.path.join(a_dir, "scene.yaml"), no_snaps)
    # a target that is not a regular file must never be renamed over (a pipe stands for
    # /dev/null, which a root run would otherwise replace)
    fifo = os.path.join(tmp, "pipe")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    bad = [
        ([a_dir, "--step", "9"], "output step 9 has no snapshot (3 snapshots, at steps 0, 5, 10); the nearest are 5 and 10"),
        ([a_dir, "--step", "11"], "the last is 10"),
        ([a_dir, "--range", "frame"], "--range frame is for --all"),
        ([no_snaps], "has no snapshots"),
        ([empty], "has no snapshots"),
        ([os.path.join(tmp, "nowhere")], "no such directory"),
        ([a_dir, "--step", "0", "--all"], "exclude each other"),
        ([a_dir, "--step", "-1"], "--step"),
        ([a_dir, "--step"], "needs a value"),
        ([a_dir, "--bogus"], "unknown option"),
        ([a_dir, "--color", "pink"], "not one of"),
        ([a_dir, "--cut", "maybe"], "not one of"),
        ([a_dir, "--show", "some"], "not one of"),
        ([a_dir, "--camera", "30,15"], "3 numbers"),
        ([a_dir, "--camera", "30,95,6"], "elevation"),
        ([a_dir, "--size", "640"], "WIDTHxHEIGHT"),
        ([a_dir, "--all", "--size", "321x180"], "even"),
        ([a_dir, "--range", "5,1"], "LO must be below HI"),
        ([a_dir, "--fov", "180"], "--fov"),
        ([a_dir, "--target", "0,,1"], "3 numbers"),
        ([a_dir, "--hammer", "no"], "not one of"),
        ([a_dir, "--chains", "yes"], "not one of"),
        ([a_dir, "--fps", "10"], "--fps is for --all"),
        ([a_dir, "-o", fifo, "--force"], "not a regular file"),
        ([a_dir, a_dir], "one run directory"),
        ([], "which run directory"),
    ]
    for args, message in bad:
        p = render(args)
        ct.check(p.returncode == 2 and message in p.stderr,
                 f"crater render {' '.join(os.path.relpath(a, tmp) if a.startswith(tmp) else a for a in args)}: "
                 f"exit 2 with \"{message}\" (exit {p.returncode}: {p.stderr.strip()})")
    ct.check(os.path.exists(fifo) and not os.path.isfile(fifo), "the pipe is still a pipe")

    # ---- a runtime failure: shaders that do not compile ----
    shaders = os.path.join(tmp, "bad_shaders")
    os.makedirs(shaders, exist_ok=True)
    for name in ("sphere.vert", "sphere.frag", "mesh.vert", "mesh.frag", "post.vert", "post.frag"):
        with open(os.path.join(shaders, name), "w") as f:
            f.write("#version 330 core\nthis is not GLSL\n")
    p = render([a_dir, "-o", os.path.join(tmp, "never.png")], env={"CRATER_SHADER_DIR": shaders})
    ct.check(p.returncode == 1 and not os.path.exists(os.path.join(tmp, "never.png")),
             f"a renderer that cannot start: exit 1 ({p.returncode}: {p.stderr.strip().splitlines()[0][:100] if p.stderr.strip() else ''})")

    # ---- --help ----
    p = ct.run(["render", "--help"], check=False)
    ct.check(p.returncode == 0 and "--all" in p.stdout and "one frame per snapshot" in p.stdout,
             "--help: exit 0, explains --all")
    ct.finish("test_render_cmd")


if __name__ == "__main__":
    main()
