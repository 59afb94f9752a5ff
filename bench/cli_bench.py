#!/usr/bin/python3
"""cli_bench: `cedar make` and `cedar mesh` end to end on the test ball (SPEC §8, examples/ball.json:
r = 5 mm at (8,8,8) in [0,16]³, δ = 2σ, b = 8) at 1/σ = 64 and 128, on 1 and 2 threads, as a user
runs them (one process per run). Per run: wall time, CPU time (user + system) and peak resident
memory, all from wait4's rusage of that child (getrusage), and the foreign load (the cores other
processes kept busy meanwhile, from /proc/stat). Then `ratio` lines against the goals of issue 19
(a ratio ≤ 1 meets its goal; the speed-ups are ≥ 1.7 goals, printed as goal / measured so that
≤ 1 meets them too).

    /usr/bin/python3 bench/cli_bench.py build/release/bin/cedar [--res 64,128] [--threads 1,2]
        [--reps 1] [--dir DIR] [--format ply]

The machines this project runs on have 2 cores that other jobs share: wall times drift with the
foreign load (printed with every row); CPU times and peak memory do not.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
BALL = os.path.join(HERE, "..", "examples", "ball.json")


def cpu_ticks():
    """(busy, total) jiffies of all cores, from /proc/stat."""
    with open("/proc/stat") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    idle = fields[3] + fields[4]  # idle + iowait
    return sum(fields) - idle, sum(fields)


def run(argv):
    """Runs argv; returns wall s, cpu s, peak RSS bytes, foreign cores, stdout."""
    hz = os.sysconf("SC_CLK_TCK")
    busy0, _ = cpu_ticks()
    t0 = time.monotonic()
    with tempfile.TemporaryFile() as errors:
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=errors)
        # communicate() would reap the child: read stdout, then wait4 for its rusage.
        out = proc.stdout.read()
        _, status, usage = os.wait4(proc.pid, 0)
        errors.seek(0)
        err = errors.read()
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - t0
    busy1, _ = cpu_ticks()
    if proc.returncode != 0:
        sys.exit(f"cli_bench: {' '.join(argv)} failed ({proc.returncode}):\n{err.decode()}")
    cpu = usage.ru_utime + usage.ru_stime
    foreign = max(0.0, ((busy1 - busy0) / hz - cpu) / wall) if wall > 0 else 0.0
    return wall, cpu, usage.ru_maxrss * 1024, foreign, out.decode()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cedar", help="the cedar executable")
    ap.add_argument("--res", default="64,128", help="resolutions 1/sigma (mm^-1)")
    ap.add_argument("--threads", default="1,2", help="thread counts")
    ap.add_argument("--reps", type=int, default=1, help="repetitions per case (median)")
    ap.add_argument("--dir", default=None, help="work directory (default: a temporary one)")
    ap.add_argument("--format", default="ply", choices=["ply", "stl", "obj"], help="mesh format")
    a = ap.parse_args()
    resolutions = [int(x) for x in a.res.split(",")]
    threads = [int(x) for x in a.threads.split(",")]
    work = a.dir or tempfile.mkdtemp(prefix="cedar-cli-bench-")
    os.makedirs(work, exist_ok=True)
    print(f"cli_bench: {a.cedar} on the test ball, {os.cpu_count()} hardware threads, in {work}")
    print(f"{'step':6} {'res':>4} {'thr':>3} {'wall s':>8} {'cpu s':>8} {'peak MB':>9} "
          f"{'foreign':>8}  notes")
    results = {}  # (step, res, threads) -> (wall, cpu, peak)
    facts = {}  # res -> dict
    for res in resolutions:
        image = os.path.join(work, f"ball{res}.cedar")
        mesh = os.path.join(work, f"ball{res}.{a.format}")
        for step in ("make", "mesh"):
            for t in threads:
                rows = []
                for _ in range(a.reps):
                    if step == "make":
                        argv = [a.cedar, "make", BALL, "--res", str(res), "-o", image,
                                "--threads", str(t)]
                    else:
                        argv = [a.cedar, "mesh", image, "-o", mesh, "--threads", str(t), "--json"]
                    rows.append(run(argv))
                wall = statistics.median(r[0] for r in rows)
                cpu = statistics.median(r[1] for r in rows)
                peak = max(r[2] for r in rows)
                foreign = statistics.mean(r[3] for r in rows)
                results[(step, res, t)] = (wall, cpu, peak)
                note = ""
                if step == "make" and res not in facts:
                    info = json.loads(run([a.cedar, "info", image, "--json"])[4])
                    if info["bytes_in_memory"] is None:  # a large v2 file: answered from its header
                        info = json.loads(run([a.cedar, "info", image, "--json", "--histogram"])[4])
                    base = run([a.cedar, "info", image])  # the process's floor (header only)
                    facts[res] = {"image_bytes": info["bytes_in_memory"], "read_peak": base[2]}
                    note = f"image {info['bytes_in_memory'] / 1e6:.1f} MB in memory"
                if step == "mesh":
                    j = json.loads(rows[-1][4])
                    facts[res]["triangles"] = j["simplices"]
                    note = f"{j['simplices']} triangles, ok {j['ok']}"
                print(f"{step:6} {res:4d} {t:3d} {wall:8.2f} {cpu:8.2f} {peak / 1e6:9.1f} "
                      f"{foreign:8.2f}  {note}", flush=True)
    print()
    for res in resolutions:
        f = facts[res]
        for step in ("make", "mesh"):
            if 1 in threads and 2 in threads:
                speedup = results[(step, res, 1)][0] / results[(step, res, 2)][0]
                print(f"ratio {step} speedup_goal/speedup res={res} {1.7 / speedup:.3f}"
                      f"  (speed-up {speedup:.2f} on 2 threads, wall)")
        top = max(threads)
        make_peak = max(results[("make", res, t)][2] for t in threads)
        print(f"ratio make peak/(1.5*image) res={res} "
              f"{make_peak / (1.5 * f['image_bytes']):.3f}")
        mesh_peak = max(results[("mesh", res, t)][2] for t in threads)
        # Beyond the image (issue 19): the process's own floor (`cedar info`, which answers a
        # version-2 file from its header) and the decoded image's memory_bytes.
        per_triangle = (mesh_peak - f["read_peak"] - f["image_bytes"]) / f["triangles"]
        print(f"ratio mesh bytes_per_triangle/40 res={res} {per_triangle / 40:.3f}"
              f"  ({per_triangle:.1f} B per triangle above the process floor and the image)")
        if res == 128:
            print(f"ratio mesh time/15s res=128 threads={top} "
                  f"{results[('mesh', res, top)][0] / 15:.3f}")
            print(f"ratio mesh peak/2.5GB res=128 {mesh_peak / 2.5e9:.3f}")


if __name__ == "__main__":
    main()
