#!/usr/bin/python3
"""amdahl_profile: the serial part of a cedar command, from one profile on one thread (issue 19).

On a machine other jobs share, wall-clock speed-ups cannot be measured; the split of the work can.
This runs the command with --threads 1 under `perf record --call-graph dwarf` and sorts every
sample by its call stack:

  P  parallel: under a oneTBB loop (parallel_for, parallel_reduce, task_group, ...)
  W  the mesh file's write (write_mesh, write_ply, AtomicFileWriter...): `cedar mesh` runs it on a
     thread of its own on more than one thread, so it overlaps the rest (--serial-write: count
     it as serial, as for `cedar make`)
  S  serial: everything else with a complete stack (from _start), the dynamic loader included
  U  stacks perf could not unwind to _start (counted as serial)

and prints T1 = S + P + W + U, the prediction T2 = S + U + (P + W) / 2 on two threads and
T1 / T2, in milliseconds of samples, with the serial part's heaviest call paths. The prediction
ignores imbalance at the end of each parallel loop and memory bandwidth shared by the threads, so
a measured speed-up is lower (issue 19: 1.60 measured where this predicted 1.75).

    /usr/bin/python3 bench/amdahl_profile.py [--freq 500] [--serial-write] [--top 12] \\
        build/release/bin/cedar mesh ball64.cedar -o ball64.ply

With --sched T the command runs with --threads 1 and with --threads T under `perf sched record`
instead, and each stretch of CPU time the T-thread run's threads got is sorted by how many of them
wanted a CPU at that moment
(running, or preempted and waiting in the run queue): with one, the work was serial; with T or
more, it filled T cores. Time with none wanting is sleep (fsync, I/O, a join). On a shared machine
the other jobs stretch every stretch alike, so the split holds; it is read from the scheduler, not
from call stacks, so oneTBB pipelines and a thread of one's own (the overlapped write) count as
what they are. It prints the CPU seconds by wanting count, the sleep, and the prediction for a
quiet machine of T cores, T_T = Σ_k CPU_k / min(k, T) + sleep, against T1 = the 1-thread run's
CPU + sleep (a spinning oneTBB worker counts as wanting: beside a serial stretch it doubles that
stretch's CPU, which the /2 halves again, so T_T stays right); --timeline S adds them per S seconds
of the run. The two runs alternate --reps times (default 3) after an untimed warm-up
run, and the medians are printed.

    /usr/bin/python3 bench/amdahl_profile.py --sched 2 [--timeline 0.1] \\
        build/release/bin/cedar mesh ball64.cedar -o ball64.ply

Needs perf (Debian: linux-perf) and permission to profile one's own processes
(kernel.perf_event_paranoid ≤ 2; perf sched needs the sched tracepoints, i.e. root or
perf_event_paranoid ≤ -1).
"""

import argparse
import bisect
import collections
import os
import re
import statistics
import subprocess
import sys
import tempfile

PARALLEL = re.compile(r"start_for|parallel_for|start_reduce|parallel_reduce|parallel_invoke|"
                      r"function_invoker|task_group|start_deterministic_reduce")
WRITE = re.compile(r"write_mesh|BackgroundWrite|write_ply|write_stl|write_obj|AtomicFileWriter")
LOADER = re.compile(r"^(_dl_|dl_main|do_lookup|_dl_relocate)")
ROOT = re.compile(r"^(_start|_dl_start_user)")


def stacks(script_text):
    """The samples of `perf script` output: one list of frames (innermost first) each."""
    found, frames = [], None
    for line in script_text.splitlines():
        if not line.strip():
            if frames is not None:
                found.append(frames)
            frames = None
        elif not line[0].isspace():
            frames = []
        elif frames is not None:
            parts = line.split(None, 1)
            if len(parts) == 2:
                frames.append(parts[1])
    if frames is not None:
        found.append(frames)
    return found


def frame_name(frame):
    """A frame without its offset, library and arguments, shortened."""
    name = re.sub(r"\+0x[0-9a-f]+.*$", "", frame)
    name = re.sub(r" \(/.*$", "", name)
    return name[:90]


# perf sched timehist --state: time, [cpu], comm[tid] or comm[tid/pid], wait, sch delay, run (ms),
# and the state the thread left the CPU in.
TIMEHIST = re.compile(r"^\s*(\d+\.\d+)\s+\[\d+\]\s+(\S.*?)\[(\d+)(?:/(\d+))?\]\s+"
                      r"([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(\S+)")
# Switched out still runnable (preempted): R; perf 6.1 prints the preempted state of newer kernels
# (TASK_REPORT_MAX) as W. S, D and the rest are sleeps.
RUNNABLE = ("R", "R+", "W")


def sched_split(timehist_text, pid, threads, timeline):
    """CPU seconds of process `pid` by the number of its threads wanting a CPU, and its sleep."""
    edges = []  # (time, +1 / −1): a thread starts / stops wanting a CPU
    runs = []  # (start, end) on a CPU
    left = {}  # tid → the state it last left the CPU in
    for line in timehist_text.splitlines():
        m = TIMEHIST.match(line)
        if not m or (m.group(4) or m.group(3)) != str(pid):
            continue
        t = float(m.group(1))
        tid = m.group(3)
        wait, delay, run = (float(m.group(k)) / 1e3 for k in (5, 6, 7))
        start = t - run
        wanting_from = start - delay
        if left.get(tid) in RUNNABLE:
            wanting_from -= wait  # the wait was in the run queue
        edges += [(wanting_from, 1), (t, -1)]
        runs.append((start, t))
        left[tid] = m.group(8)
    if not runs:
        return None
    edges.sort()
    pieces = []  # (start, end, wanting)
    count, at = 0, edges[0][0]
    for time, d in edges:
        if time > at:
            pieces.append((at, time, count))
        count, at = count + d, time
    first, last = pieces[0][0], pieces[-1][1]
    starts = [p[0] for p in pieces]
    cpu = collections.Counter()
    bins = int((last - first) / timeline) + 1 if timeline else 0
    line_cpu = [collections.Counter() for _ in range(bins)]
    def spread(a, b, add):
        """add(bin, seconds) for the part of [a, b) in each timeline bin."""
        k = min(int((a - first) / timeline), bins - 1)
        while a < b:
            end = b if k == bins - 1 else min(b, first + (k + 1) * timeline)
            add(k, end - a)
            a, k = end, k + 1

    for rs, re_ in runs:
        i = max(0, bisect.bisect_right(starts, rs) - 1)
        while i < len(pieces) and pieces[i][0] < re_:
            s, e, k = pieces[i]
            a, b = max(s, rs), min(e, re_)
            wanting = min(max(k, 1), threads)
            if b > a:
                cpu[wanting] += b - a
                if bins:
                    spread(a, b, lambda j, o: line_cpu[j].update({wanting: o}))
            i += 1
    asleep = sum(e - s for s, e, k in pieces if k <= 0)
    line_sleep = [0.0] * bins
    for s, e, k in pieces:
        if k <= 0 and bins:
            spread(s, e, lambda j, o: line_sleep.__setitem__(j, line_sleep[j] + o))
    return cpu, asleep, last - first, line_cpu, line_sleep


def sched_record(command, pid_dir):
    """perf sched timehist --state of one run of `command`, and the command's pid."""
    data = os.path.join(pid_dir, "sched.data")
    pid_file = os.path.join(pid_dir, "pid")
    # The command's own pid: the shell writes its pid, then execs the command in its place.
    script = 'echo $$ > "$0"; exec "$@"'
    subprocess.run(["perf", "sched", "record", "-q", "-o", data, "--", "sh", "-c", script,
                    pid_file] + command, check=True, stdout=subprocess.DEVNULL)
    pid = int(open(pid_file).read())
    text = subprocess.run(["perf", "sched", "timehist", "-i", data, "--state"], check=True,
                          capture_output=True, text=True, errors="replace").stdout
    return text, pid


def run_sched(a):
    """Runs on 1 thread and on T, alternated --reps times after one untimed warm-up run, each split
    by the scheduler's record; the medians of T1 and of the predicted T_T."""
    t1s, predictions, serials = [], [], []
    with tempfile.TemporaryDirectory(prefix="cedar-amdahl-") as work:
        # Warm-up: memory the machine took back since the last run (free page reporting under a
        # hypervisor) is faulted in again at a cost (issue 19: up to 0.45 s of system time in
        # to_mesh) by whichever run comes first.
        subprocess.run(a.command + ["--threads", str(a.sched)], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for rep in range(a.reps):
            found = {}
            for t in (1, a.sched):
                text, pid = sched_record(a.command + ["--threads", str(t)], work)
                last = rep == a.reps - 1
                found[t] = sched_split(text, pid, t, a.timeline if t == a.sched and last else 0)
                if found[t] is None:
                    print(f"amdahl_profile: no scheduler events of the command on {t} threads",
                          file=sys.stderr)
                    return 1
            cpu1, asleep1 = found[1][0], found[1][1]
            t1 = sum(cpu1.values()) + asleep1
            cpu, asleep, span, line_cpu, line_sleep = found[a.sched]
            work_t = sum(cpu.values())
            predicted = sum(c / k for k, c in cpu.items()) + asleep
            t1s.append(t1)
            predictions.append(predicted)
            serials.append(cpu[1])
            print(f"run {rep + 1}: 1 thread {sum(cpu1.values()):.3f} s CPU + {asleep1:.3f} s "
                  f"asleep = T1 {t1:.3f} s; {a.sched} threads: CPU s by threads wanting a CPU " +
                  ", ".join(f"{k}{'+' if k == a.sched else ''}: {cpu[k]:.3f}"
                            for k in range(1, a.sched + 1)) +
                  f" (all {work_t / max(t1 - asleep1, 1e-9):.3f}x the 1-thread CPU), asleep "
                  f"{asleep:.3f} s, span {span:.3f} s; predicted T{a.sched} {predicted:.3f} s: "
                  f"{t1 / predicted:.2f}x")
    t1 = statistics.median(t1s)
    predicted = statistics.median(predictions)
    print(f"amdahl_profile --sched {a.sched}: {' '.join(a.command)}")
    print(f"median of {a.reps}: T1 {t1:.3f} s, serial CPU on {a.sched} threads "
          f"{statistics.median(serials):.3f} s, predicted T{a.sched} = sum of CPU_k / k + asleep "
          f"= {predicted:.3f} s on {a.sched} quiet cores: speed-up T1/T{a.sched} "
          f"{t1 / predicted:.2f}")
    for b, c in enumerate(line_cpu):
        print(f"  {b * a.timeline:7.2f} s: " +
              "  ".join(f"cpu@{k} {1e3 * c[k]:6.1f} ms" for k in range(1, a.sched + 1)) +
              f"  asleep {1e3 * line_sleep[b]:6.1f} ms")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--freq", type=int, default=500, help="samples per second (perf -F)")
    ap.add_argument("--serial-write", action="store_true",
                    help="count the mesh file's write as serial (it overlaps only in cedar mesh)")
    ap.add_argument("--top", type=int, default=12, help="serial call paths to print")
    ap.add_argument("--sched", type=int, default=0, metavar="T",
                    help="split by the scheduler's record of a run on T threads instead")
    ap.add_argument("--timeline", type=float, default=0.0, metavar="S",
                    help="with --sched: the split per S seconds of the (last) run")
    ap.add_argument("--reps", type=int, default=3,
                    help="with --sched: pairs of runs (1 and T threads, alternated); medians")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="the cedar command line")
    a = ap.parse_args()
    if not a.command:
        ap.error("give the cedar command line")
    if a.sched < 0 or a.timeline < 0 or a.reps < 1:
        ap.error("--sched and --timeline take positive values")
    if a.sched:
        return run_sched(a)
    command = a.command + ["--threads", "1"]
    with tempfile.TemporaryDirectory(prefix="cedar-amdahl-") as work:
        data = os.path.join(work, "perf.data")
        subprocess.run(["perf", "record", "-q", "-F", str(a.freq), "--call-graph", "dwarf,65528",
                        "-o", data, "--"] + command, check=True, stdout=subprocess.DEVNULL)
        text = subprocess.run(["perf", "script", "-i", data], check=True, capture_output=True,
                              text=True, errors="replace").stdout
    counts = collections.Counter()
    serial_paths = collections.Counter()
    for frames in stacks(text):
        if not a.serial_write and any(WRITE.search(f) for f in frames):
            counts["W"] += 1
        elif any(PARALLEL.search(f) for f in frames):
            counts["P"] += 1
        elif not frames or not ROOT.match(frames[-1]):
            counts["U"] += 1
        else:
            counts["S"] += 1
            if any(LOADER.match(f) for f in frames):
                counts["loader"] += 1
                serial_paths["(dynamic loader: relocations)"] += 1
            else:
                ours = [frame_name(f) for f in frames if "cedar" in f or "CLI::" in f]
                serial_paths[" < ".join(ours[:2]) or frame_name(frames[0])] += 1

    def ms(k):
        return 1000.0 * counts[k] / a.freq

    t1 = ms("S") + ms("P") + ms("W") + ms("U")
    t2 = ms("S") + ms("U") + (ms("P") + ms("W")) / 2
    print(f"amdahl_profile: {' '.join(command)}")
    print(f"T1 {t1:.0f} ms of samples: S {ms('S'):.0f} (loader {ms('loader'):.0f}), "
          f"P {ms('P'):.0f}, W {ms('W'):.0f}, U {ms('U'):.0f}")
    if t2 > 0:
        print(f"predicted T2 = S + U + (P + W)/2 = {t2:.0f} ms: speed-up {t1 / t2:.2f} on 2 threads")
    print("serial call paths (ms):")
    for path, k in serial_paths.most_common(a.top):
        print(f"  {1000.0 * k / a.freq:7.1f}  {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
