#!/usr/bin/env python3
"""A settled bed of about N grains for `crater bench --packing`, tiled from the bench's own.

Settling a million grains from a loose lattice takes a day on two cores; the memory and speed
of the engine at that size do not need a bed that settled on its own, only one as dense and
as connected. This cuts the square inscribed in the shipped 20,000-grain bed
(src/app/bench_bed.bin, settled by crater bench), lays copies of it side by side over the
disk of the cylinder `crater bench --particles N` would use (radius 0.875 m sqrt(N / 20000)),
and drops the grains that fall outside the wall or overlap a grain of the neighbouring tile by
more than 1 % of their radius. The bench's untimed warm-up steps then let the seams settle.

usage: tests/bench/tile_bed.py N OUT.csv [--bed src/app/bench_bed.bin]
prints the options to give crater bench: --packing OUT.csv --set container.diameter=D ...
"""
import argparse
import math
import os
import struct
import sys
import zlib

MAGIC = b"crater-bench-bed 1\n"


def read_bench_bed(path):
    data = open(path, "rb").read()
    if not data.startswith(MAGIC):
        sys.exit("tile_bed.py: %s is not a bench bed" % path)
    _key, n, radius, quantum, size = struct.unpack_from("<QqddQ", data, len(MAGIC))
    raw = zlib.decompress(data[len(MAGIC) + 40:])
    if size != len(data) - len(MAGIC) - 40 or len(raw) != 12 * n:
        sys.exit("tile_bed.py: %s is damaged" % path)
    q = struct.unpack("<%di" % (3 * n), raw)
    return [(q[i] * quantum, q[n + i] * quantum, q[2 * n + i] * quantum) for i in range(n)], radius


def lay_tiles(tile, side, half, R, r):
    """Copies of the square tile over the disk of radius R, without grains that clash."""
    k = int(math.ceil(R / side)) + 1
    cell = 2.0 * r
    grid = {}
    kept = []
    for ix in range(-k, k + 1):
        for iy in range(-k, k + 1):
            ox, oy = ix * side, iy * side
            if math.hypot(max(abs(ox) - half, 0.0), max(abs(oy) - half, 0.0)) > R:
                continue
            for x, y, z in tile:
                x, y = x + ox, y + oy
                if math.hypot(x, y) > R - r:
                    continue
                cx, cy, cz = int(math.floor(x / cell)), int(math.floor(y / cell)), int(math.floor(z / cell))
                # only grains of other tiles can clash: a tile's own grains overlap by their
                # settled amount, far below 1 % of r
                if any((px - x) ** 2 + (py - y) ** 2 + (pz - z) ** 2 < (1.99 * r) ** 2
                       for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                       for (px, py, pz) in grid.get((cx + dx, cy + dy, cz + dz), ())):
                    continue
                grid.setdefault((cx, cy, cz), []).append((x, y, z))
                kept.append((x, y, z))
    return kept


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("n", type=int, help="grains wanted (about)")
    ap.add_argument("out", help="packing CSV to write")
    ap.add_argument("--bed", default=os.path.join(here, "..", "..", "src", "app", "bench_bed.bin"))
    a = ap.parse_args()
    grains, r = read_bench_bed(a.bed)
    source_radius = 0.875  # the bench bed's cylinder
    half = 0.95 * source_radius / math.sqrt(2.0)  # the inscribed square, away from the wall
    tile = [g for g in grains if abs(g[0]) < half and abs(g[1]) < half]
    side = 2.0 * half
    # the tiles of the disk hold about N grains; the seams drop some, so a second pass widens
    # the disk by what the first one lost
    per_area = len(tile) / (side * side)
    R = math.sqrt(a.n / per_area / math.pi) + r
    kept = lay_tiles(tile, side, half, R, r)
    if len(kept) < a.n:
        R = r + (R - r) * math.sqrt(a.n / len(kept))
        kept = lay_tiles(tile, side, half, R, r)
    with open(a.out, "w") as f:
        f.write("x,y,z,r\n")
        for x, y, z in kept:
            f.write("%.7f,%.7f,%.7f,%r\n" % (x, y, z, r))
    height = max(z for _, _, z in kept) + 2 * r
    print("--packing %s --set container.diameter=%.6g --set container.height=%.6g   # %d grains"
          % (a.out, 2 * R, max(8.0, 2 * height), len(kept)))


if __name__ == "__main__":
    main()
