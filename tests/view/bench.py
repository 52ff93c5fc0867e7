#!/usr/bin/env python3
"""Benchmark (not a test): time per /api/frame request of `crater view` on the paper's bed.

    python3 tests/view/bench.py BUILD_DIR [--frames 12] [--width 960] [--height 540] [--count 73318]

Writes a one-step synthetic run (test_view_fixture: the demo bed of src/render, COUNT particles
in a 3.5 m cylinder filled to 1.9 m, fragments under its crater included: intact grains are
dropped from the top to make room for them) into a temporary
folder, serves it, warms up (snapshot load, first frame), then asks for FRAMES frames one
after another, each from a new azimuth so none comes from the cache, as a drag does. Prints
the median and mean wall time per request seen by the client, the server's own render +
PNG time (its Server-Timing header) and the PNG size."""
import argparse
import http.client
import json
import os
import re
import statistics
import subprocess
import tempfile
import time

ap = argparse.ArgumentParser()
ap.add_argument("build")
ap.add_argument("--frames", type=int, default=12)
ap.add_argument("--width", type=int, default=960)
ap.add_argument("--height", type=int, default=540)
ap.add_argument("--count", type=int, default=73318)
ap.add_argument("--color", default="generation")
ap.add_argument("--nice", type=int, default=None,
                help="run the server at this nice level (root: negative, to measure it on a shared machine)")
ap.add_argument("--play", type=int, default=0, metavar="STEPS",
                help="also time playing through STEPS steps (one frame per step, a snapshot load each)")
a = ap.parse_args()
crater = os.path.join(a.build, "src", "crater")
fixture = os.path.join(a.build, "tests", "test_view_fixture")

with tempfile.TemporaryDirectory() as tmp:
    run = os.path.join(tmp, "run")
    subprocess.run([fixture, run, "--steps", str(max(1, a.play)), "--count", str(a.count), "--total", str(a.count),
                    "--diameter", "3.5", "--depth", "1.9"],
                   check=True)
    prefix = ["nice", "-n", str(a.nice)] if a.nice is not None else []
    server = subprocess.Popen(prefix + [crater, "view", run, "--port", "0"], stdout=subprocess.PIPE, text=True)
    try:
        port = int(re.search(r"127\.0\.0\.1:(\d+)", server.stdout.readline()).group(1))
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=120)

        def get(path):
            t0 = time.perf_counter()
            conn.request("GET", path)
            r = conn.getresponse()
            body = r.read()
            return r.status, body, 1e3 * (time.perf_counter() - t0), r.getheader("Server-Timing", "")

        status, body, ms, _ = get("/api/info?step=0")
        info = json.loads(body)
        print(f"snapshot: {info['particles']} particles ({info['fragments']} fragments); first load {ms:.0f} ms")
        base = f"/api/frame?step=0&w={a.width}&h={a.height}&color={a.color}&cid=1"
        for k in range(2):
            get(base + f"&az={-40 - k}")
        def cpu_seconds():
            # the server's user + system time: less dependent on other work on the machine
            fields = open(f"/proc/{server.pid}/stat").read().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

        wall, server_ms, sizes, stages = [], [], [], []
        cpu0 = cpu_seconds()
        for k in range(a.frames):
            status, body, ms, timing = get(base + f"&az={30 + 3 * k}&el={15 + k % 5}")
            assert status == 200, status
            wall.append(ms)
            m = re.search(r"dur=([0-9.]+)", timing)
            server_ms.append(float(m.group(1)) + float(re.search(r"png;dur=([0-9.]+)", timing).group(1)) if m else float("nan"))
            stages.append(dict((k, float(v)) for k, v in re.findall(r"(\w+);dur=([0-9.]+)", timing)))
            sizes.append(len(body))
        print(f"{a.width}x{a.height}, colour {a.color}, {a.frames} frames: "
              f"median {statistics.median(wall):.1f} ms per request (mean {statistics.mean(wall):.1f}, "
              f"min {min(wall):.1f}, max {max(wall):.1f}); server render + PNG median "
              f"{statistics.median(server_ms):.1f} ms; PNG {statistics.mean(sizes) / 1024:.0f} KiB")
        cpu_per_frame = 1e3 * (cpu_seconds() - cpu0) / a.frames
        print(f"server CPU time {cpu_per_frame:.1f} ms per frame (all its threads; {os.cpu_count()} cores; "
              f"load average {os.getloadavg()[0]:.2f})")
        print("server stages, median ms: " + ", ".join(
            f"{k} {statistics.median(s[k] for s in stages):.1f}" for k in stages[0]))
        play_ms = None
        if a.play > 1:
            times = []
            for step in range(a.play):
                status, body, ms, _ = get(f"/api/frame?step={step}&w={a.width}&h={a.height}&color={a.color}&cid=2&az=77")
                assert status == 200, status
                times.append(ms)
            play_ms = statistics.median(times[1:])
            print(f"playing {a.play} steps: median {play_ms:.1f} ms per step ({1e3 / play_ms:.1f} frames/s)")
        print(json.dumps({"particles": info["particles"], "width": a.width, "height": a.height,
                          "median_ms": round(statistics.median(wall), 1),
                          "server_median_ms": round(statistics.median(server_ms), 1),
                          "server_cpu_ms_per_frame": round(cpu_per_frame, 1),
                          "play_median_ms": play_ms and round(play_ms, 1)}))
    finally:
        server.terminate()
        server.wait(timeout=30)
