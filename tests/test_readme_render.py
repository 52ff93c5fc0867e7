"""Every `crater render` command the README shows works (issue: the README's `--step 62`
failed on the demo it had just built).

The commands are read from README.md itself (each line of a code block that starts with
`crater render`, its trailing comment dropped) and run, as written, against a small run in
place of out/demo: the 800-grain bed of scenes/tiny.yaml, one blow of 0.13 s with a snapshot
at every output step of 2 ms, so that it has the output steps the README names (steps 0 to
66). Each command must exit 0 and write what it names (-o FILE, or DIR/render_N.png, or
DIR/movie.mp4).

usage: test_readme_render.py CRATER SOURCE_DIR
"""
import os
import re
import shlex
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cratertest as ct  # noqa: E402


def readme_render_commands(path):
    commands, fenced = [], False
    for line in open(path, encoding="utf-8"):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        in_code = fenced or line.startswith("    ")
        text = line.strip()
        if in_code and text.startswith("crater render "):
            commands.append(shlex.split(text, comments=True))
    return commands


def main():
    tmp = ct.workdir("readme-render")
    run_dir = os.path.join(tmp, "demo")
    shutil.rmtree(run_dir, ignore_errors=True)
    ct.run(["run", ct.scene("tiny.yaml"), "--set", "tamping.blows=1", "--set", "tamping.max_blow_time=0.13",
            "--set", "output.every=0.002", "--set", "output.snapshot_every=0.002",
            "--set", "output.impact_time=1", "--set", "settle.max_time=0.3",
            "-o", run_dir, "--beds", os.path.join(tmp, "beds"), "--no-render", "--quiet"])
    steps = sorted(int(f[9:-4]) for f in os.listdir(os.path.join(run_dir, "snapshots")) if f.startswith("snapshot_"))
    ct.check(steps == list(range(len(steps))) and len(steps) >= 66,
             f"the small run has a snapshot at each output step 0..{len(steps) - 1}")

    commands = readme_render_commands(os.path.join(ct.SOURCE, "README.md"))
    ct.check(len(commands) >= 4, f"the README shows {len(commands)} crater render commands")
    for words in commands:
        args = [run_dir if w == "out/demo" else w for w in words[1:]]
        shown = " ".join(words)
        out = None
        if "-o" in args:
            out = os.path.join(tmp, args[args.index("-o") + 1])
        elif "--all" in args:
            out = os.path.join(run_dir, "movie.mp4")
        elif "--step" in args:
            out = os.path.join(run_dir, "render_%s.png" % args[args.index("--step") + 1])
        else:
            out = os.path.join(run_dir, "render_%d.png" % steps[-1])
        if out and os.path.exists(out) and not out.endswith("movie.mp4"):
            os.unlink(out)
        p = subprocess.run([ct.CRATER] + args, cwd=tmp, capture_output=True, text=True)
        ct.check(p.returncode == 0 and os.path.exists(out),
                 f"README: `{shown}`: exit {p.returncode}, {os.path.relpath(out, tmp)} written {p.stderr.strip()[-300:]}")
    ct.finish("test_readme_render")


if __name__ == "__main__":
    main()
