#!/usr/bin/python3
"""mpi_bench: `mpirun -n 2 cedar-mpi make` against `cedar make --threads 2` on the test ball
(SPEC §8, examples/ball.json: r = 5 mm at (8,8,8) in [0,16]³, δ = 2σ, b = 8) at 1/σ = 128 and
256, at equal cores (issue 17, docs/mpi.md "Benchmark"): per run the wall time, the CPU time, the
peak resident memory of the largest process and of all processes together, and the foreign load
(the cores other processes kept busy meanwhile); then the overhead ratio MPI / threads (goal
≤ 1.10) and a byte comparison of the two files (they must be identical).

    /usr/bin/python3 bench/mpi_bench.py build/release/bin/cedar build/release/bin/cedar-mpi
        [--res 128,256] [--ranks 2] [--reps 1] [--dir DIR] [--mpirun mpirun]

Each rank runs under /usr/bin/time (its own peak RSS); the rows alternate between the two
programs, so that drifts in the foreign load hit both alike. Runs as root set OpenMPI's
OMPI_ALLOW_RUN_AS_ROOT(_CONFIRM).
"""

import argparse
import filecmp
import os
import statistics
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_bench import BALL, run  # noqa: E402  (wall, cpu, peak, foreign load of one child)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cedar", help="the cedar executable")
    ap.add_argument("cedar_mpi", help="the cedar-mpi executable")
    ap.add_argument("--res", default="128,256", help="resolutions 1/sigma (mm^-1)")
    ap.add_argument("--ranks", type=int, default=2, help="MPI ranks = threads of the plain run")
    ap.add_argument("--reps", type=int, default=1, help="repetitions per case (median)")
    ap.add_argument("--dir", default=None, help="work directory (default: a temporary one)")
    ap.add_argument("--mpirun", default="mpirun", help="the mpirun to use")
    a = ap.parse_args()
    if os.geteuid() == 0:
        os.environ["OMPI_ALLOW_RUN_AS_ROOT"] = "1"
        os.environ["OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"] = "1"
    work = a.dir or tempfile.mkdtemp(prefix="cedar-mpi-bench-")
    os.makedirs(work, exist_ok=True)
    p = a.ranks
    print(f"mpi_bench: test ball, {os.cpu_count()} hardware threads, load average "
          f"{os.getloadavg()[0]:.2f} before, in {work}")
    print(f"{'run':28} {'res':>4} {'wall s':>8} {'cpu s':>8} {'peak MB':>9} {'sum MB':>8} "
          f"{'foreign':>8}")
    summary = []
    for res in [int(x) for x in a.res.split(",")]:
        plain_out = os.path.join(work, f"ball{res}-threads.cedar")
        mpi_out = os.path.join(work, f"ball{res}-mpi.cedar")
        rows = {"threads": [], "mpi": []}
        for _ in range(a.reps):
            argv = [a.cedar, "make", BALL, "--res", str(res), "-o", plain_out, "--threads", str(p)]
            r = run(argv)  # cli_bench.run: a dict (wall, cpu, peak, foreign, load, out, err)
            rows["threads"].append((r["wall"], r["cpu"], r["peak"], r["peak"], r["foreign"]))
            rss = os.path.join(work, "rss")
            # Each rank under /usr/bin/time: its own peak RSS in rss.<rank>.
            wrapped = ["sh", "-c",
                       f'exec /usr/bin/time -f %M -o {rss}.$OMPI_COMM_WORLD_RANK "$@"', "sh",
                       a.cedar_mpi, "make", BALL, "--res", str(res), "-o", mpi_out,
                       "--threads", "1"]
            m = run([a.mpirun, "--oversubscribe", "-n", str(p)] + wrapped)
            per_rank = []
            for r in range(p):
                with open(f"{rss}.{r}") as f:
                    per_rank.append(int(f.read().split()[-1]) * 1024)
            rows["mpi"].append((m["wall"], m["cpu"], max(per_rank), sum(per_rank), m["foreign"]))
        for name, label in (("threads", f"cedar make --threads {p}"),
                            ("mpi", f"mpirun -n {p} cedar-mpi make")):
            r = rows[name]
            med = [statistics.median(x[k] for x in r) for k in range(2)]
            peak, total = max(x[2] for x in r), max(x[3] for x in r)
            foreign = statistics.mean(x[4] for x in r)
            print(f"{label:28} {res:4d} {med[0]:8.2f} {med[1]:8.2f} {peak / 1e6:9.1f} "
                  f"{total / 1e6:8.1f} {foreign:8.2f}", flush=True)
        same = filecmp.cmp(plain_out, mpi_out, shallow=False)
        overhead = (statistics.median(x[0] for x in rows["mpi"]) /
                    statistics.median(x[0] for x in rows["threads"]))
        cpu_ratio = (statistics.median(x[1] for x in rows["mpi"]) /
                     statistics.median(x[1] for x in rows["threads"]))
        summary.append((res, overhead, cpu_ratio, same, os.path.getsize(plain_out)))
    print()
    for res, overhead, cpu_ratio, same, size in summary:
        print(f"ratio mpi/threads wall res={res} {overhead:.3f}  (goal <= 1.10; cpu ratio "
              f"{cpu_ratio:.3f})")
        print(f"cmp res={res} {'identical' if same else 'DIFFERENT'} ({size} bytes)")
    if not all(s[3] for s in summary):
        sys.exit("mpi_bench: the outputs differ")


if __name__ == "__main__":
    main()
