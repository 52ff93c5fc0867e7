"""crater bench under mpirun: the bench bed split over 2 and 3 ranks steps to the same bits as
one process on one and on two threads (the JSON line's bed_hash, FNV-1a of every grain's x,
v and w after the timed steps), and the split's report adds up: the ranks own every grain
once, hold ghosts, and send them each step.

usage: test_bench_mpi.py CRATER SOURCE MPIEXEC"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
import cratertest as t  # noqa: E402

mpiexec = sys.argv[3]
work = t.workdir("bench-mpi")
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1")
# 60 steps from the shipped bed: the first builds the pair list (the split hands the grains out)
args = ["bench", "--quiet", "--steps", "60", "--relax", "0", "--cache", os.path.join(work, "cache")]


def bench(prefix, extra):
    p = subprocess.run(prefix + [t.CRATER] + args + extra, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise SystemExit("%s failed (%d):\n%s%s" % (" ".join(prefix + [t.CRATER] + args + extra), p.returncode,
                                                     p.stdout, p.stderr))
    return json.loads(p.stdout.splitlines()[-1]), p.stdout


one, _ = bench([], ["--threads", "1"])
two_threads, _ = bench([], ["--threads", "2"])
t.check(one["bed_hash"] == two_threads["bed_hash"], "one process: the same bits on 1 and 2 threads")
t.check("ranks" not in one, "one process reports no ranks")
for ranks in (2, 3):
    j, text = bench([mpiexec, "--oversubscribe", "-np", str(ranks)], ["--threads", "1"])
    t.check(j.get("ranks") == ranks, "%d ranks: the JSON line says %d ranks" % (ranks, ranks))
    t.check(j["bed_hash"] == one["bed_hash"],
            "%d ranks: the bed steps to the one-process bits (%s, one process %s)" % (ranks, j["bed_hash"], one["bed_hash"]))
    t.check(j["particles"] == 20000 and sum(j["rank_own"]) == 20000,
            "%d ranks: the ranks own the 20,000 grains once between them (%r)" % (ranks, j["rank_own"]))
    t.check(all(g > 0 for g in j["rank_ghosts"]) and all(b > 0 for b in j["rank_ghost_bytes_per_step"]),
            "%d ranks: every rank holds ghosts and sends its own to a neighbour each step" % ranks)
    # a ghost's update is its x, v and w: 72 bytes; every ghost held was sent by its owner
    t.check(sum(j["rank_ghost_bytes_per_step"]) == 72 * sum(j["rank_ghosts"]),
            "%d ranks: 72 bytes a ghost a step (%r bytes for %r ghosts)" % (ranks, j["rank_ghost_bytes_per_step"], j["rank_ghosts"]))
    t.check(text.count("  rank ") == ranks, "%d ranks: a line for each rank" % ranks)
t.finish("test_bench_mpi")
