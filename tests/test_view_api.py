#!/usr/bin/env python3
"""crater view's HTTP API against malformed, oversized and hostile requests (stdlib only).

    python3 tests/test_view_api.py CRATER TEST_VIEW_FIXTURE WORK_DIR

Writes a synthetic live run (2 steps, CSVs still .partial) with TEST_VIEW_FIXTURE, serves it
with `crater view --port 0` and checks: the routes, every parameter's parsing and range
checks (with their messages), path traversal in all its spellings, unknown routes, methods
and hosts, oversized requests, a slow client holding a connection while others are served,
several clients at once, superseded frames (204), picking against the rendered pixels, the
run growing and finishing, and that DIR is never written. The server must answer after
each of them. Ends with 'N passed, M failed'."""
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import urllib.request
import zlib

CRATER, FIXTURE, WORK = sys.argv[1:4]
RUN = os.path.join(WORK, "run")
passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL:", what, flush=True)


def raw(request, timeout=30.0, port=None):
    """sends bytes as they are, returns (status, headers, body); status 0 when closed"""
    s = socket.create_connection(("127.0.0.1", port or PORT), timeout=timeout)
    try:
        s.sendall(request)
        data = b""
        while True:
            try:
                chunk = s.recv(65536)
            except (ConnectionResetError, socket.timeout):
                break
            if not chunk:
                break
            data += chunk
    finally:
        s.close()
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.split(b"\r\n")
    try:
        status = int(lines[0].split()[1])
    except (IndexError, ValueError):
        return 0, {}, data
    headers = {}
    for line in lines[1:]:
        k, _, v = line.partition(b":")
        headers[k.strip().lower().decode()] = v.strip().decode("latin-1")
    return status, headers, body


def get(target, host="127.0.0.1", extra=b""):
    return raw(b"GET " + target.encode("latin-1") + b" HTTP/1.1\r\nHost: " + host.encode() +
               b"\r\nConnection: close\r\n" + extra + b"\r\n")


def alive(what):
    status, _, body = get("/api/steps")
    check(status == 200 and body.startswith(b"{"), f"server answers after {what} (got {status})")


def png_size(body):
    if body[:8] != b"\x89PNG\r\n\x1a\n":
        return None
    return struct.unpack(">II", body[16:24])


def png_rgb(data):
    pos, idat, w, h = 8, b"", 0, 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            w, h = struct.unpack(">II", body[:8])
        elif kind == b"IDAT":
            idat += body
    raw_bytes, stride, rows, prev, i = zlib.decompress(idat), w * 3, [], bytearray(w * 3), 0
    for _ in range(h):
        f, line = raw_bytes[i], bytearray(raw_bytes[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - 3] if x >= 3 else 0
            b, c = prev[x], (prev[x - 3] if x >= 3 else 0)
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, rows


def listing(path):
    out = {}
    for root, dirs, files in os.walk(path):
        for name in files + dirs:
            p = os.path.join(root, name)
            st = os.stat(p)
            out[os.path.relpath(p, path)] = (st.st_size, st.st_mtime_ns)
    return out


def expect(target, status, message=None, what=None):
    got, headers, body = get(target)
    text = body.decode("utf-8", "replace")
    ok = got == status and (message is None or message in text)
    check(ok, f"{what or target}: expected {status} {message or ''!r}, got {got} {text.strip()[:160]!r}")
    return got, headers, body


# ---- command line ----
def run_cli(args, timeout=20):
    p = subprocess.run([CRATER, "view"] + args, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


shutil.rmtree(RUN, ignore_errors=True)
subprocess.run([FIXTURE, RUN, "--steps", "2", "--count", "1500", "--unfinished"], check=True)
rc, out = run_cli([])
check(rc == 2 and "usage" in out, f"no DIR: exit 2 with usage ({rc})")
rc, out = run_cli([os.path.join(WORK, "no-such-run")])
check(rc == 2 and "no-such-run" in out, f"missing DIR: exit 2 naming it ({rc} {out.strip()})")
rc, out = run_cli([WORK + "/..", "--port", "0"])
check(rc == 2 and "not a crater run" in out, f"a folder that is not a run: exit 2 ({rc} {out.strip()})")
rc, out = run_cli([RUN, "--bind", "999.1.1.1"])
check(rc == 2 and "999.1.1.1" in out, f"bad --bind: exit 2 ({rc} {out.strip()})")
rc, out = run_cli([RUN, "--bind", "localhost.example"])
check(rc == 2, f"--bind with a name: exit 2 ({rc})")
rc, out = run_cli([RUN, "--port", "70000"])
check(rc == 2 and "--port" in out, f"--port out of range: exit 2 ({rc} {out.strip()})")
rc, out = run_cli([RUN, "--port", "12ab"])
check(rc == 2, f"--port not a number: exit 2 ({rc})")
rc, out = run_cli([RUN, "--colour", "x"])
check(rc == 2 and "unknown option" in out, f"unknown option: exit 2 ({rc})")
rc, out = run_cli(["--help"])
check(rc == 0 and "--bind" in out and "127.0.0.1" in out, "--help")

# ---- the server ----
server = subprocess.Popen([CRATER, "view", RUN, "--port", "0"], stdout=subprocess.PIPE, text=True)
line = server.stdout.readline()
check("http://127.0.0.1:" in line, f"prints the URL on 127.0.0.1 ({line.strip()})")
PORT = int(line.split("http://127.0.0.1:")[1].split("/")[0])

# a second server on the same port fails cleanly
rc, out = run_cli([RUN, "--port", str(PORT)])
check(rc == 1 and "port" in out, f"port in use: exit 1 ({rc} {out.strip()})")

# only loopback: the port is not open on another address of this machine
try:
    other = socket.gethostbyname(socket.gethostname())
except OSError:
    other = None
if other and not other.startswith("127."):
    s = socket.socket()
    s.settimeout(2)
    check(s.connect_ex((other, PORT)) != 0, f"not reachable on {other}")
    s.close()

# ---- routes ----
status, headers, body = expect("/", 200)
check(headers.get("content-type", "").startswith("text/html") and b"app.js" in body, "/ is the page")
for asset, kind in (("/app.js", "text/javascript"), ("/style.css", "text/css")):
    status, headers, body = expect(asset, 200)
    check(headers.get("content-type", "").startswith(kind), f"{asset} content type")
status, _, body = expect("/api/steps", 200)
steps = json.loads(body)
check(steps["count"] == 2 and steps["finished"] is False and len(steps["times"]) == 2, f"steps: {steps}")
status, _, body = expect("/api/info?step=1", 200)
info = json.loads(body)
check(info["step"] == 1 and info["blow"] == 1 and abs(info["crater_depth"] - 0.04) < 1e-12 and info["particles"] > 1500,
      f"info: {info}")
status, _, body = expect("/api/series", 200)
series = json.loads(body)
check(len(series["stress"]["t"]) == len(series["stress"]["v"]) > 50, "series: stress vs time from the .partial file")
status, headers, body = expect("/api/frame?step=1&w=320&h=180&color=stress&az=40&el=20&dist=5&cut=1&cut_angle=30"
                               "&show=fragments&mingen=0&cid=7&overlay=1", 200)
check(headers.get("content-type") == "image/png" and png_size(body) == (320, 180), "frame is a 320x180 PNG")
step_info = json.loads(headers.get("x-crater-step", "{}"))
check(step_info.get("step") == 1 and step_info.get("blow") == 1, f"the frame carries its step's figures: {step_info}")
check("render;dur=" in headers.get("server-timing", "") or "cache;dur=" in headers.get("server-timing", ""),
      "Server-Timing header")
status, _, body = expect("/api/frame?step=0&w=320&h=180&mingen=2", 200)
check(png_size(body) == (320, 180), "frame with generation >= 2 only")
status, _, body = expect("/api/pick?step=1&w=320&h=180&x=160&y=110", 200)
pick = json.loads(body)
check(pick["hit"] in ("particle", "hammer", None), f"pick answers: {pick}")
status, _, body = expect("/api/pick?step=0&w=320&h=180&x=1&y=1", 200)
check(json.loads(body)["hit"] is None, "pick in the sky hits nothing")

# ---- path traversal and unknown routes: nothing outside the fixed routes is ever served ----
for target in ["/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/%2E%2E%2F%2E%2E%2Fetc%2Fpasswd",
               "/..%2f..%2fetc%2fpasswd", "/api/../../../etc/passwd", "/api/frame/../../scene.yaml",
               "//etc/passwd", "/scene.yaml", "/snapshots/snapshot_000000.vtp", "/snapshots/snapshots.pvd",
               "/timeseries.csv.partial", "/api", "/api/", "/api/steps/", "/API/STEPS", "/index.html",
               "/app.js%00.png", "/%00", "/api/nope", "/favicon.ico", "/app.js/..", "/.%2e/etc/passwd"]:
    status, _, body = get(target)
    check(status in (400, 404) and b"root:" not in body and b"name:" not in body,
          f"{target}: refused ({status} {body[:80]!r})")
alive("path traversal")
expect("/?file=../../etc/passwd", 400, "unknown parameter 'file'")
expect("/api/steps?dir=/etc", 400, "unknown parameter 'dir'")
expect("/api/info?step=../../etc/passwd", 400, "step: not an integer")

# ---- parameters ----
F = "/api/frame?w=320&h=180&"
cases = [
    ("/api/frame?w=320&h=180", 400, "missing parameter 'step'"),
    ("/api/frame?step=0&h=180", 400, "missing parameter 'w'"),
    (F + "step=abc", 400, "step: not an integer"),
    (F + "step=1.5", 400, "step: not an integer"),
    (F + "step=-1", 400, "out of range"),
    (F + "step=%2B1", 400, "not an integer"),
    (F + "step=%201", 400, "not an integer"),
    (F + "step=99999999999999999999", 400, "not an integer"),
    (F + "step=2147483648", 400, "out of range"),
    (F + "step=7", 404, "no step 7"),
    (F + "step", 400, "has no value"),
    (F + "step=", 400, "has no value"),
    (F + "step=0&step=1", 400, "given twice"),
    (F + "step=0&az=nan", 400, "az: not a finite number"),
    (F + "step=0&az=NaN", 400, "not a finite number"),
    (F + "step=0&az=inf", 400, "not a finite number"),
    (F + "step=0&az=-Infinity", 400, "not a finite number"),
    (F + "step=0&az=1e400", 400, "not a finite number"),
    (F + "step=0&az=0x10", 400, "not a finite number"),
    (F + "step=0&az=1e9", 400, "out of range"),
    (F + "step=0&az=12deg", 400, "not a finite number"),
    (F + "step=0&el=90", 400, "el: 90 is out of range"),
    (F + "step=0&el=-100", 400, "out of range"),
    (F + "step=0&dist=0", 400, "dist: 0 is out of range"),
    (F + "step=0&dist=-5", 400, "out of range"),
    (F + "step=0&cut_angle=1000", 400, "out of range"),
    (F + "step=0&cut=yes", 400, "cut: 'yes' is not one of 0, 1"),
    (F + "step=0&color=purple", 400, "color: 'purple' is not one of generation"),
    (F + "step=0&color=STRESS", 400, "not one of"),
    (F + "step=0&show=none", 400, "show: 'none' is not one of all, fragments"),
    (F + "step=0&mingen=65", 400, "mingen: 65 is out of range"),
    (F + "step=0&mingen=-1", 400, "out of range"),
    (F + "step=0&cid=-3", 400, "out of range"),
    (F + "step=0&foo=1", 400, "unknown parameter 'foo'"),
    (F + "step=0&x=1", 400, "unknown parameter 'x'"),
    ("/api/frame?step=0&w=0&h=180", 400, "w: 0 is out of range"),
    ("/api/frame?step=0&w=100000&h=180", 400, "out of range"),
    ("/api/frame?step=0&w=2560&h=1600", 400, "pixels is more than"),
    ("/api/frame?step=0&w=320&h=-5", 400, "out of range"),
    ("/api/pick?step=0&w=320&h=180&x=10", 400, "missing parameter 'y'"),
    ("/api/pick?step=0&w=320&h=180&x=-1&y=5", 400, "x: -1 is out of range"),
    ("/api/pick?step=0&w=320&h=180&x=321&y=5", 400, "out of range"),
    ("/api/pick?step=0&w=320&h=180&x=nan&y=5", 400, "not a finite number"),
    ("/api/pick?step=5&w=320&h=180&x=1&y=5", 404, "no step 5"),
    ("/api/info", 400, "missing parameter 'step'"),
    ("/api/info?step=2", 404, "no step 2"),
    ("/api/info?step=1e3", 400, "not an integer"),
    (F + "step=0&az=" + "1" * 41, 400, "value too long"),
    (F + "step=0&" + "&".join(f"p{k}=1" for k in range(30)), 400, "too many parameters"),
]
for target, status, message in cases:
    expect(target, status, message)
alive("bad parameters")

# ---- methods, hosts and malformed requests ----
for method in (b"POST", b"PUT", b"DELETE", b"OPTIONS"):
    status, headers, _ = raw(method + b" /api/steps HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\n"
                             b"Connection: close\r\n\r\n")
    check(status == 405, f"{method.decode()}: 405 ({status})")
status, _, body = get("/api/steps", host="evil.example.com")
check(status == 403, f"a foreign Host header (DNS rebinding): 403 ({status})")
for host in ("127.attacker.example", "127.0.0.1.attacker.example", "localhost.attacker.example", "[::2]:80", ""):
    status, _, _ = get("/api/steps", host=host)
    check(status in (400, 403), f"Host {host!r}: refused ({status})")
status, _, _ = get("/api/steps", host="127.0.0.2:%d" % PORT)
check(status == 200, f"Host 127.0.0.2: 200 ({status})")
status, _, _ = get("/api/steps", host="localhost:%d" % 1)
check(status == 200, f"Host localhost: 200 ({status})")
status, _, _ = raw(b"HELLO\r\n\r\n")
check(status in (0, 400), f"garbage request line: 400 or closed ({status})")
status, _, _ = raw(b"GET /api/steps HTTP/1.1\r\nHost: 127.0.0.1\r\nBad Header Without Colon\r\n\r\n")
check(status in (0, 400), f"malformed header: 400 or closed ({status})")
status, _, _ = raw(b"GET /api/steps HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 5\r\nConnection: close\r\n\r\nhello")
check(status in (200, 400), f"GET with a body ({status})")
alive("malformed requests")

# ---- oversized requests ----
status, _, _ = get("/api/frame?step=0&w=320&h=180&az=" + "1" * 100000)
check(status in (0, 400, 413, 414, 431), f"100 kB query: refused ({status})")
status, _, _ = get("/api/steps?" + "a=1&" * 20000)
check(status in (0, 400, 413, 414, 431), f"20000 parameters: refused ({status})")
status, _, _ = get("/api/steps", extra=b"X-Big: " + b"x" * 200000 + b"\r\n")
check(status in (0, 400, 413, 431), f"200 kB header: refused ({status})")
status, _, _ = get("/" + "a" * 60000)
check(status in (0, 400, 404, 414, 431), f"60 kB path: refused ({status})")
alive("oversized requests")

# ---- a slow client holds a connection (half a request) while others are served ----
slow = socket.create_connection(("127.0.0.1", PORT))
slow.sendall(b"GET /api/steps HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
slow2 = socket.create_connection(("127.0.0.1", PORT))  # connected, says nothing
t0 = time.monotonic()
for k in range(5):
    status, _, _ = get("/api/info?step=0")
    check(status == 200, f"served while a slow client waits ({status})")
status, _, body = get("/api/frame?step=0&w=320&h=180&cid=99")
check(status == 200 and png_size(body) == (320, 180), "a frame while a slow client waits")
print(f"served beside the slow client in {time.monotonic() - t0:.1f} s")  # reported, not asserted
slow.close()
slow2.close()

# ---- clients trickling a header line a second on every connection: each has 8 s to send
#      its whole request, so the connections come free while the trickle goes on ----
stop_trickle = threading.Event()


def trickler():
    try:
        s = socket.create_connection(("127.0.0.1", PORT), timeout=5)
        s.sendall(b"GET /api/steps HTTP/1.1\r\nHost: 127.0.0.1\r\n")
        for k in range(40):
            if stop_trickle.wait(1.0):
                break
            s.sendall(b"X-Slow-%d: 1\r\n" % k)
    except OSError:
        pass  # refused (every connection taken) or shut down by the deadline: as intended


trickle_end = time.monotonic() + 40  # how long the tricklers would hold on without the deadline
tricklers = [threading.Thread(target=trickler) for _ in range(140)]
for t in tricklers:
    t.start()
time.sleep(1.5)
answered = False
while not answered and time.monotonic() < trickle_end:
    status, _, _ = get("/api/info?step=0")
    answered = status == 200
    if not answered:
        time.sleep(0.5)
check(answered, "answered while 140 clients trickle their headers (the deadline freed the connections)")
stop_trickle.set()
for t in tricklers:
    t.join()
alive("trickling clients")

# ---- several clients at once ----
results = []


def client(k):
    st, _, b = get(f"/api/frame?step={k % 2}&w=320&h=180&az={10 * k}&cid={1000 + k}")
    results.append((st, png_size(b)))


threads = [threading.Thread(target=client, args=(k,)) for k in range(8)]
for t in threads:
    t.start()
for t in threads:
    t.join()
check(len(results) == 8 and all(st == 200 and size == (320, 180) for st, size in results),
      f"8 clients at once all get their frame: {results}")

# ---- one client dragging: queued frames are superseded by its newer ones (204) ----
socks = []
for k in range(8):
    s = socket.create_connection(("127.0.0.1", PORT), timeout=60)
    s.sendall(f"GET /api/frame?step=1&w=640&h=360&az={100 + 7 * k}&cid=42 HTTP/1.1\r\nHost: 127.0.0.1\r\n"
              f"Connection: close\r\n\r\n".encode())
    socks.append(s)
    time.sleep(0.003)
codes = []
for s in socks:
    data = b""
    while True:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
    s.close()
    codes.append(int(data.split()[1]) if data else 0)
check(all(c in (200, 204) for c in codes) and codes.count(200) >= 1 and codes.count(204) >= 1,
      f"a dragging client's older frames are superseded: {codes}")
alive("superseded frames")

# ---- picking agrees with the picture: sky where it hits nothing ----
q = "step=0&w=320&h=180&overlay=0&az=10&el=20"
st, _, body = get("/api/frame?" + q)
w, h, rows = png_rgb(body)
agree = total = 0
for y in range(8, h, 17):
    for x in range(8, w, 19):
        _, _, b = get(f"/api/pick?{q}&x={x + 0.5}&y={y + 0.5}")
        hit = json.loads(b)["hit"] is not None
        bright = min(rows[y][3 * x:3 * x + 3]) > 200
        total += 1
        agree += hit == (not bright)
check(agree >= 0.9 * total, f"pick agrees with the rendered pixels at {agree} of {total} points")

# ---- the run grows: new steps appear, then it finishes ----
before = listing(RUN)
subprocess.run([FIXTURE, RUN, "--first", "2", "--steps", "1", "--count", "1500", "--unfinished"], check=True)
status, _, body = get("/api/steps")
steps = json.loads(body)
check(steps["count"] == 3 and not steps["finished"], f"a new step appears: {steps['count']}")
expect("/api/info?step=2", 200)
subprocess.run([FIXTURE, RUN, "--first", "3", "--steps", "1", "--count", "1500"], check=True)
status, _, body = get("/api/steps")
steps = json.loads(body)
check(steps["count"] == 4 and steps["finished"], f"the run finishes: {steps['count']} {steps['finished']}")
status, _, body = get("/api/series")
check(len(json.loads(body)["blows"]) >= 1, "blows.csv read once finished")

# ---- never writes into DIR ----
before = listing(RUN)
for target in ["/api/steps", "/api/series", "/api/info?step=3", "/api/frame?step=3&w=320&h=180",
               "/api/pick?step=3&w=320&h=180&x=100&y=100"]:
    get(target)
check(listing(RUN) == before, "DIR unchanged by serving")

# ---- a damaged snapshot: an error for that step, the others still served ----
damaged = os.path.join(RUN, "snapshots", "snapshot_000003.vtp")
with open(damaged, "r+b") as f:
    f.truncate(4000)
expect("/api/frame?step=3&w=320&h=180&az=1", 500, "cannot read its snapshot")
expect("/api/info?step=3", 500, "step 3")
os.remove(damaged)
expect("/api/info?step=3", 500, "snapshot file missing")
expect("/api/frame?step=2&w=320&h=180", 200)

# ---- stops cleanly ----
alive("everything")
server.send_signal(signal.SIGTERM)
try:
    rc = server.wait(timeout=20)
except subprocess.TimeoutExpired:
    server.kill()
    rc = -1
check(rc == 0, f"SIGTERM stops the server with status 0 ({rc})")

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
