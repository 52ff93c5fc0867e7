#!/usr/bin/env python3
"""The expected scaling of one bed split over many ranks, from what two ranks measured here.

Reads the JSON line of a split `crater bench` (split_bench.sh keeps it as split.json), the
one-process rate on one core of the same bed, and the bed's packing, and prints the step
time, the speed-up and the share spent in messages at 2, 64 and 1,024 ranks for

  - strong scaling: the measured bed (a million grains) over R ranks;
  - weak scaling: a bed of n grains per rank (the measured bed's size) on R ranks;

and the bed size per rank below which the messages take longer than the work. Two layouts:
the slabs along z that crater builds today (two neighbours; possible while a slab is thicker
than its ghost layers), and compact blocks (ranges along a space-filling curve, the next step
of docs/design/one-bed-over-ranks.md: 26 neighbours), with the ghost shell as thick as
measured or one cell thinner. The network is an assumption: per-message latency ALPHA, link
bandwidth BETA, collectives in log2 R rounds, an all-to-all over R ranks R empty messages.

What is measured (the inputs) and what is assumed (the flags) are printed first.

usage: tests/bench/split_model.py SPLIT.json RATE_ONE_CORE PACKING.csv CONTAINER_DIAMETER
                                  [--alpha 2e-6] [--beta 1e10] [--empty 2e-7]
"""
import argparse
import json
import math


def bed_density(packing, diameter):
    """Grains per m^3 of the bed: N over the cylinder up to the highest grain top."""
    n, top = 0, 0.0
    with open(packing) as f:
        for line in f:
            parts = line.split(",")
            try:
                z, r = float(parts[2]), float(parts[3])
            except (ValueError, IndexError):
                continue  # the header
            n += 1
            top = max(top, z + r)
    area = math.pi * diameter * diameter / 4.0
    return n / (area * top), top, area


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("split_json")
    ap.add_argument("rate_one", type=float, help="particle-steps/s of one process on one core, same bed")
    ap.add_argument("packing")
    ap.add_argument("diameter", type=float, help="the container's diameter, m")
    ap.add_argument("--alpha", type=float, default=2e-6, help="latency of a message, s (InfiniBand: 1-2 us)")
    ap.add_argument("--beta", type=float, default=1e10, help="bandwidth of a rank's link, B/s (100 Gb/s: 1.25e10)")
    ap.add_argument("--empty", type=float, default=2e-7, help="cost of one empty message in an all-to-all, s")
    a = ap.parse_args()
    j = json.loads(open(a.split_json).read().splitlines()[-1])
    N = j["particles"]
    rho, height, area = bed_density(a.packing, a.diameter)
    t_grain = 1.0 / a.rate_one                       # s per grain-step, one core
    ghosts = sum(j["rank_ghosts"]) / len(j["rank_ghosts"])
    shell = ghosts / (rho * area)                    # m: each of the two ranks has one face
    # every ghost held was sent by its rank: bytes sent over ghosts held, summed over ranks
    bytes_per_ghost = sum(j["rank_ghost_bytes_per_step"]) / sum(j["rank_ghosts"])
    block_bytes = j["rank_block_bytes_per_step"][0] / N  # B per grain of the whole bed, to every rank
    reductions = j["rank_reductions_per_step"][0]
    # two of the step's reductions are block totals (an Allgather of counts, then an
    # Allgatherv of the sums), one a single Allreduce: 2 * 2 + 1 collectives
    collectives = 2 * (reductions - 1) + 1
    # what a rank's step costs over what its own grains cost, measured: its ghosts' pairs
    step = j["seconds"] / j["steps"]
    own = sum(j["rank_own"]) / len(j["rank_own"])
    ghost_work = max(0.0, (step / t_grain - own) / ghosts)
    cell = 2 * 0.04 + 0.008
    print("measured: %d grains, %.0f a m^3 (bed %.2f m high); one core %.3g particle-steps/s (%.3g us a grain-step)"
          % (N, rho, height, a.rate_one, 1e6 * t_grain))
    print("          two ranks: %.0f ghosts a rank (a shell %.3f m = %.2f cells thick), %.0f bytes a ghost a step,"
          % (ghosts, shell, shell / cell, bytes_per_ghost))
    print("          %d reductions a step (%d collectives), %.3f bytes a grain of the bed gathered by every rank,"
          % (reductions, collectives, block_bytes))
    print("          a ghost costs %.2f of an own grain's work (from the split step time, waits included)" % ghost_work)
    print("assumed:  latency %.1f us, bandwidth %.3g B/s, %.2f us an empty message of an all-to-all\n"
          % (1e6 * a.alpha, a.beta, 1e6 * a.empty))

    def cube_ghosts(n, h):
        s = (n / rho) ** (1.0 / 3.0)
        return rho * ((s + 2 * h) ** 3 - s ** 3)

    def slab_ghosts(R, h):
        # a slab across the whole bed's area: ghosts on both faces, one face for two ranks
        return (1 if R == 2 else 2) * rho * area * h

    def step_time(n, g, R, total, neighbours, alltoall):
        work = (n + ghost_work * g) * t_grain
        if R == 1:
            return work, 0.0
        rounds = math.ceil(math.log2(R))
        halo = neighbours * a.alpha + bytes_per_ghost * g / a.beta
        gather = block_bytes * total / a.beta
        coll = collectives * rounds * a.alpha
        a2a = (R * a.empty) if alltoall else 0.0
        return work, halo + gather + coll + a2a

    layouts = [
        ("slabs, as built", lambda n, R, total: slab_ghosts(R, shell), 2, True),
        ("blocks, shell as built", lambda n, R, total: cube_ghosts(n, shell), 26, True),
        ("blocks, one cell, neighbour messages", lambda n, R, total: cube_ghosts(n, cell), 26, False),
    ]
    layers = height / cell
    print("strong scaling, the %d-grain bed (%.0f cell layers: slabs need at least %.0f grains a rank to be "
          "thicker than their two ghost shells):" % (N, layers, 2 * shell * rho * area))
    print("  %-38s %6s %10s %10s %9s %11s" % ("layout", "ranks", "grains", "ghosts", "speed-up", "in messages"))
    t1 = N * t_grain
    for name, ghosts_of, nb, a2a in layouts:
        for R in (2, 64, 1024):
            n = N / R
            if name.startswith("slabs") and n < 2 * shell * rho * area:
                print("  %-38s %6d %10.0f %10s %9s %11s" % (name, R, n, "-", "-", "(too thin)"))
                continue
            g = ghosts_of(n, R, N)
            w, c = step_time(n, g, R, N, nb, a2a)
            print("  %-38s %6d %10.0f %10.0f %9.1f %10.0f %%" % (name, R, n, g, t1 / (w + c), 100 * c / (w + c)))
    print("\nweak scaling, %d grains a rank (efficiency: one rank's step time over R ranks'):" % N)
    print("  %-38s %6s %10s %10s %11s" % ("layout", "ranks", "ghosts", "efficiency", "in messages"))
    for name, ghosts_of, nb, a2a in layouts[1:]:
        for R in (2, 64, 1024):
            g = ghosts_of(N, R, N * R)
            w, c = step_time(N, g, R, N * R, nb, a2a)
            print("  %-38s %6d %10.0f %9.0f %% %10.0f %%" % (name, R, g, 100 * t1 / (w + c), 100 * c / (w + c)))
    print("\nthe grains a rank below which its ghosts outnumber its own grains (their pairs are worked twice):")
    for name, h in (("blocks, shell as built", shell), ("blocks, one cell", cell)):
        s = 2 * h / (2 ** (1.0 / 3.0) - 1)
        print("  %-38s %8.0f grains a rank" % (name, rho * s ** 3))
    print("\nthe grains a rank below which its messages take longer than its work (strong scaling of the bed):")
    for name, ghosts_of, nb, a2a in layouts[1:]:
        for R in (64, 1024):
            lo, hi = 1.0, 1e9
            for _ in range(200):
                n = math.sqrt(lo * hi)
                g = ghosts_of(n, R, n * R)
                w, c = step_time(n, g, R, n * R, nb, a2a)
                lo, hi = (n, hi) if c > w else (lo, n)
            print("  %-38s %6d ranks: %8.0f grains a rank (%.0f in all)" % (name, R, lo, lo * R))


if __name__ == "__main__":
    main()
