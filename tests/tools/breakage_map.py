#!/usr/bin/env python3
"""Where the fragments of a run are: a table of fragment mass by depth and by distance from the
hammer axis, read from a run's snapshot (the last one by default).

usage: breakage_map.py RUN_DIR [--snapshot FILE] [--surface Z] [--bin B] [--csv OUT]

Depth is measured down from the untamped surface (--surface, default: the run's z_ref, the
height of the hammer's bottom face when it was first placed, from timeseries.csv: hammer_z at
the first row); distance is from the hammer axis (the snapshot's hammer_axis_xy). Fragment
mass is reported as the fraction of the mass in each bin that belongs to fragments (generation
>= 1). The .vtp is decoded here with the standard library (appended, zlib-compressed arrays),
independently of crater's own reader.
"""
import argparse
import csv
import math
import os
import re
import struct
import sys
import xml.etree.ElementTree as ET
import zlib

TYPES = {"Float64": "d", "Float32": "f", "Int64": "q", "Int32": "i", "UInt8": "B"}


def read_vtp(path):
    data = open(path, "rb").read()
    at = data.index(b"<AppendedData")
    under = data.index(b"_", at) + 1
    xml_text = data[:at].decode() + "</VTKFile>"
    root = ET.fromstring(xml_text)
    arrays = {}
    for da in root.iter("DataArray"):
        code = TYPES[da.get("Type") or da.get("type")]
        off = under + int(da.get("offset"))
        nblocks, block, last = struct.unpack_from("<QQQ", data, off)
        sizes = struct.unpack_from("<%dQ" % nblocks, data, off + 24)
        pos = off + 24 + 8 * nblocks
        raw = b""
        for s in sizes:
            raw += zlib.decompress(data[pos:pos + s])
            pos += s
        n = len(raw) // struct.calcsize(code)
        arrays[da.get("Name")] = struct.unpack("<%d%s" % (n, code), raw)
    return arrays


def last_snapshot(run_dir):
    snap = os.path.join(run_dir, "snapshots")
    files = sorted(f for f in os.listdir(snap) if re.match(r"snapshot_\d+\.vtp$", f))
    if not files:
        sys.exit("breakage_map: no snapshots in %s" % snap)
    return os.path.join(snap, files[-1])


def surface_of(run_dir):
    path = os.path.join(run_dir, "timeseries.csv")
    if not os.path.exists(path):  # a run still going
        path += ".partial"
    with open(path) as f:
        for row in csv.DictReader(f):
            if float(row["hammer_z"]) > 0:
                return float(row["hammer_z"]) + float(row["crater_depth"])
    sys.exit("breakage_map: no hammer in timeseries.csv; give --surface")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--snapshot")
    ap.add_argument("--surface", type=float)
    ap.add_argument("--bin", type=float, default=0.1, help="bin width, m (default 0.1)")
    ap.add_argument("--csv", help="write the depth x distance table here")
    a = ap.parse_args()
    path = a.snapshot or last_snapshot(a.run_dir)
    arr = read_vtp(path)
    surface = a.surface if a.surface is not None else surface_of(a.run_dir)
    ax, ay = arr["hammer_axis_xy"]
    pts, rad, gen = arr["Points"], arr["radius"], arr["generation"]
    n = len(rad)
    by_depth, by_dist, cells = {}, {}, {}
    total = [0.0, 0.0]
    moments = [0.0, 0.0, 0.0]  # fragment mass, mass x depth, mass x distance
    for i in range(n):
        x, y, z = pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]
        m = rad[i] ** 3
        frag = gen[i] > 0
        depth = surface - z
        dist = math.hypot(x - ax, y - ay)
        kd, kr = int(math.floor(depth / a.bin)), int(math.floor(dist / a.bin))
        for table, key in ((by_depth, kd), (by_dist, kr), (cells, (kd, kr))):
            t = table.setdefault(key, [0.0, 0.0])
            t[0] += m
            t[1] += m if frag else 0.0
        total[0] += m
        if frag:
            total[1] += m
            moments[0] += m
            moments[1] += m * depth
            moments[2] += m * dist
    print("%s: %d particles, fragment mass %.1f %% of the bed" % (path, n, 100 * total[1] / total[0]))
    if moments[0] > 0:
        print("fragment mass centroid: depth %.3f m below the surface, %.3f m from the axis"
              % (moments[1] / moments[0], moments[2] / moments[0]))
    print("\n%-16s %12s %14s" % ("depth (m)", "bed mass %", "fragments %"))
    for k in sorted(by_depth):
        m, f = by_depth[k]
        print("%6.2f to %6.2f %12.1f %14.1f" % (k * a.bin, (k + 1) * a.bin, 100 * m / total[0], 100 * f / m))
    print("\n%-16s %12s %14s" % ("distance (m)", "bed mass %", "fragments %"))
    for k in sorted(by_dist):
        m, f = by_dist[k]
        print("%6.2f to %6.2f %12.1f %14.1f" % (k * a.bin, (k + 1) * a.bin, 100 * m / total[0], 100 * f / m))
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["depth_min", "depth_max", "distance_min", "distance_max", "mass_fraction_of_bed",
                        "fragment_fraction"])
            for (kd, kr) in sorted(cells):
                m, fr = cells[(kd, kr)]
                w.writerow([kd * a.bin, (kd + 1) * a.bin, kr * a.bin, (kr + 1) * a.bin, m / total[0], fr / m])


if __name__ == "__main__":
    main()
