"""Helpers for tests that drive the crater binary: run it, read its CSV outputs."""
import csv
import os
import struct
import subprocess
import sys
import tempfile
import time

CRATER = sys.argv[1] if len(sys.argv) > 1 else "crater"
SOURCE = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..")
failures = []
checks = []


def scene(name):
    return os.path.join(SOURCE, "scenes", name)


def run(args, env=None, check=True):
    full_env = dict(os.environ)
    full_env.update(env or {})
    p = subprocess.run([CRATER] + args, capture_output=True, text=True, env=full_env)
    if check and p.returncode != 0:
        raise SystemExit(f"crater {' '.join(args)} failed ({p.returncode}):\n{p.stderr}")
    return p


def rows(path):
    with open(path, newline="") as f:
        return [{k: float(v) if k not in ("blow",) else int(v) for k, v in r.items()} for r in csv.DictReader(f)]


def check(cond, what):
    checks.append(what)
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def workdir(name):
    base = os.environ.get("CRATER_TEST_TMP") or tempfile.mkdtemp(prefix=name + "-")
    os.makedirs(base, exist_ok=True)
    return base


def finish(name):
    """Exit status for ctest: 1 when a check failed or when none ran (a test that checks
    nothing passes nothing)."""
    print(f"{name}: {len(checks)} checks, {len(failures)} failed")
    if not checks:
        print(f"{name}: no check ran")
    sys.exit(1 if failures or not checks else 0)


_VTK_TYPES = {"Float64": ("d", 8), "Float32": ("f", 4), "Int64": ("q", 8), "Int32": ("i", 4),
              "UInt8": ("B", 1)}


def read_vtp(path):
    """The arrays of a .vtp crater wrote (appended, zlib blocks): {name: [values]} for the
    FieldData, PointData, Points and the cells' arrays (standard library only)."""
    import xml.etree.ElementTree as ET
    import zlib
    data = open(path, "rb").read()
    start = data.index(b"<AppendedData")
    base = data.index(b"_", start) + 1
    root = ET.fromstring(data[:start] + b"</VTKFile>")
    order = "<" if root.get("byte_order") == "LittleEndian" else ">"
    out = {}
    for array in root.iter("DataArray"):
        code, size = _VTK_TYPES[array.get("type")]
        at = base + int(array.get("offset"))
        nblocks, _, _ = struct.unpack_from(order + "3Q", data, at)
        sizes = struct.unpack_from(order + "%dQ" % nblocks, data, at + 24)
        raw, at = bytearray(), at + 24 + 8 * nblocks
        for s in sizes:
            raw += zlib.decompress(data[at:at + s])
            at += s
        out[array.get("Name")] = list(struct.unpack(order + "%d%s" % (len(raw) // size, code), bytes(raw)))
    return out


def read_checkpoint(path):
    """The parts of a state file this test needs, read from the format itself (statefile.c:
    "CRATERST", u32 version, blocks of u64 length + bytes, FNV-1a 64 checksum; the blocks are
    tag, run progress, scalars, (name, array) per particle field, index_of_id, the pairs' a,
    b, shear, dmax and reference overlaps, then four hammer blocks). The run progress starts
    with the run's phase (1: inside a blow) and the blow's number."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"CRATERST":
        return None
    pos, blocks = 12, []
    while pos + 8 < len(data):
        (n,) = struct.unpack_from("<Q", data, pos)
        blocks.append(data[pos + 8:pos + 8 + n])
        pos += 8 + n
    (version,) = struct.unpack_from("<I", data, 8)
    phase, blow = struct.unpack_from("<ii", blocks[1], 0)
    names = [i for i, b in enumerate(blocks) if b == b"generation"]
    generations = struct.unpack("<%di" % (len(blocks[names[0] + 1]) // 4), blocks[names[0] + 1]) if names else ()
    offsets = struct.unpack("<%dd" % (len(blocks[-5]) // 8), blocks[-5])
    return {"version": version, "phase": phase, "blow": blow, "fragments": sum(1 for g in generations if g > 0),
            "relaxing": sum(1 for o in offsets if o > 0)}


def new_versions(path, proc, seconds):
    """Yields each time the file at path is there anew (a new mtime), polled every 50 ms while
    proc runs, for up to seconds: a run's checkpoint, renamed into place whole, so that what is
    read then is what --resume reads."""
    deadline, last = time.monotonic() + seconds, None
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
        try:
            mtime = os.stat(path).st_mtime_ns
        except FileNotFoundError:
            continue
        if mtime != last:
            last = mtime
            yield
