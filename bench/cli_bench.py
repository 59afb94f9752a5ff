#!/usr/bin/python3
"""cli_bench: `cedar make` and `cedar mesh` end to end on the test ball (SPEC §8, examples/ball.json:
r = 5 mm at (8,8,8) in [0,16]³, δ = 2σ, b = 8) at 1/σ = 64 and 128, on 1 and 2 threads, as a user
runs them (one process per run). Per run: wall time, CPU time (user + system) and peak resident
memory, all from wait4's rusage of that child (getrusage); the load average before it (uptime) and
the foreign load (the cores other processes kept busy meanwhile, from /proc/stat); for `mesh`, the
phase times it prints with --verbose (read, to_mesh, checks, min_angle, write). The thread counts
are interleaved, repetition by repetition (1, 2, 1, 2, …), so that a change of the machine's load
falls on both alike. Then `ratio` lines against the goals of issue 19 (a ratio ≤ 1 meets its goal;
the speed-ups are ≥ 1.7 goals, printed as goal / measured so that ≤ 1 meets them too), on wall and
on CPU time.

    /usr/bin/python3 bench/cli_bench.py build/release/bin/cedar [--res 64,128] [--threads 1,2]
        [--reps 1] [--dir DIR] [--format ply]

The machines this project runs on have 2 cores that other jobs share: wall times drift with the
foreign load (printed with every row); CPU times and peak memory do not. A wall time is only a
claim about the machine when its row's foreign load is near 0.
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
BALL = os.path.join(HERE, "..", "examples", "ball.json")
PHASE = re.compile(r"^cedar: mesh: (\S+)\s+([0-9.]+) s wall\s+([0-9.]+) s cpu\s+([0-9.]+) MB peak"
                   r"(?:\s+([0-9.]+) s system\s+([0-9]+) faults)?$")


def cpu_ticks():
    """(busy, total) jiffies of all cores, from /proc/stat."""
    with open("/proc/stat") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    idle = fields[3] + fields[4]  # idle + iowait
    return sum(fields) - idle, sum(fields)


def load_average():
    """The 1-minute load average (what uptime prints first)."""
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def run(argv):
    """Runs argv; returns a dict: wall s, cpu s, peak bytes, foreign cores, load, out, err."""
    hz = os.sysconf("SC_CLK_TCK")
    load = load_average()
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
    return {"wall": wall, "cpu": cpu, "peak": usage.ru_maxrss * 1024, "foreign": foreign,
            "load": load, "out": out.decode(), "err": err.decode()}


def phases(err):
    """The --verbose phase lines of `cedar mesh`: {phase: (wall, cpu, peak MB, system s)} (system
    0 from a cedar that does not print it)."""
    found = {}
    for line in err.splitlines():
        m = PHASE.match(line)
        if m:
            found[m.group(1)] = tuple(float(m.group(i) or 0) for i in (2, 3, 4, 5))
    return found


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
    print(f"{'step':6} {'res':>4} {'thr':>3} {'rep':>3} {'wall s':>8} {'cpu s':>8} {'peak MB':>9} "
          f"{'load':>6} {'foreign':>8}  notes")
    results = {}  # (step, res, threads) -> dict of medians
    facts = {}  # res -> dict
    phase_rows = {}  # (res, threads) -> list of phase dicts
    for res in resolutions:
        image = os.path.join(work, f"ball{res}.cedar")
        mesh = os.path.join(work, f"ball{res}.{a.format}")
        for step in ("make", "mesh"):
            rows = {t: [] for t in threads}
            for rep in range(a.reps):
                for t in threads:  # interleaved: 1, 2, 1, 2, ...
                    if step == "make":
                        argv = [a.cedar, "make", BALL, "--res", str(res), "-o", image,
                                "--threads", str(t)]
                    else:
                        argv = [a.cedar, "mesh", image, "-o", mesh, "--threads", str(t), "--json",
                                "--verbose"]
                    r = run(argv)
                    rows[t].append(r)
                    note = ""
                    if step == "make" and res not in facts:
                        info = json.loads(run([a.cedar, "info", image, "--json"])["out"])
                        if info["bytes_in_memory"] is None:  # a large v2 file: its header only
                            info = json.loads(
                                run([a.cedar, "info", image, "--json", "--histogram"])["out"])
                        base = run([a.cedar, "info", image])  # the process's floor (header only)
                        facts[res] = {"image_bytes": info["bytes_in_memory"],
                                      "read_peak": base["peak"]}
                        note = f"image {info['bytes_in_memory'] / 1e6:.1f} MB in memory"
                    if step == "mesh":
                        j = json.loads(r["out"])
                        facts[res]["triangles"] = j["simplices"]
                        note = f"{j['simplices']} triangles, ok {j['ok']}"
                        phase_rows.setdefault((res, t), []).append(phases(r["err"]))
                    print(f"{step:6} {res:4d} {t:3d} {rep:3d} {r['wall']:8.2f} {r['cpu']:8.2f} "
                          f"{r['peak'] / 1e6:9.1f} {r['load']:6.2f} {r['foreign']:8.2f}  {note}",
                          flush=True)
            for t in threads:
                results[(step, res, t)] = {
                    "wall": statistics.median(r["wall"] for r in rows[t]),
                    "cpu": statistics.median(r["cpu"] for r in rows[t]),
                    "peak": max(r["peak"] for r in rows[t]),
                    "load": statistics.mean(r["load"] for r in rows[t]),
                    "foreign": statistics.mean(r["foreign"] for r in rows[t]),
                }
    print()
    print("mesh phases (median over the repetitions; wall s / cpu s of which system s, peak MB at "
          "the phase's end)")
    order = ["read", "to_mesh", "adaptive", "write", "checks", "min_angle", "certify",
             "write_wait", "free"]
    for (res, t), reps in sorted(phase_rows.items()):
        names = [p for p in order if any(p in r for r in reps)]
        cells = []
        for p in names:
            wall = statistics.median(r[p][0] for r in reps if p in r)
            cpu = statistics.median(r[p][1] for r in reps if p in r)
            peak = max(r[p][2] for r in reps if p in r)
            system = statistics.median(r[p][3] for r in reps if p in r)
            cells.append(f"{p} {wall:.2f}/{cpu:.2f}/{system:.2f} ({peak:.0f})")
        print(f"  res={res} threads={t}: " + ", ".join(cells))
    print()
    for res in resolutions:
        f = facts[res]
        for step in ("make", "mesh"):
            if 1 in threads and 2 in threads:
                one, two = results[(step, res, 1)], results[(step, res, 2)]
                speedup = one["wall"] / two["wall"]
                print(f"ratio {step} speedup_goal/speedup res={res} {1.7 / speedup:.3f}"
                      f"  (speed-up {speedup:.2f} on 2 threads, wall; load {one['load']:.1f} and "
                      f"{two['load']:.1f}; CPU {one['cpu']:.2f} s and {two['cpu']:.2f} s)")
        top = max(threads)
        make_peak = max(results[("make", res, t)]["peak"] for t in threads)
        print(f"ratio make peak/(1.5*image) res={res} "
              f"{make_peak / (1.5 * f['image_bytes']):.3f}")
        mesh_peak = max(results[("mesh", res, t)]["peak"] for t in threads)
        # Beyond the image (issue 19): the process's own floor (`cedar info`, which answers a
        # version-2 file from its header) and the decoded image's memory_bytes.
        per_triangle = (mesh_peak - f["read_peak"] - f["image_bytes"]) / f["triangles"]
        print(f"ratio mesh bytes_per_triangle/40 res={res} {per_triangle / 40:.3f}"
              f"  ({per_triangle:.1f} B per triangle above the process floor and the image)")
        if res == 128:
            m = results[("mesh", res, top)]
            print(f"ratio mesh time/15s res=128 threads={top} {m['wall'] / 15:.3f}"
                  f"  (wall {m['wall']:.2f} s at load {m['load']:.1f}, foreign "
                  f"{m['foreign']:.2f} cores; CPU {m['cpu']:.2f} s)")
            print(f"ratio mesh peak/2.5GB res=128 {mesh_peak / 2.5e9:.3f}")


if __name__ == "__main__":
    main()
