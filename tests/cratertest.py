"""Helpers for tests that drive the crater binary: run it, read its CSV outputs."""
import csv
import os
import subprocess
import sys
import tempfile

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
    import struct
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
