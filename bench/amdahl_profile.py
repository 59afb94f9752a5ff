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

Needs perf (Debian: linux-perf) and permission to profile one's own processes
(kernel.perf_event_paranoid ≤ 2).
"""

import argparse
import collections
import os
import re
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--freq", type=int, default=500, help="samples per second (perf -F)")
    ap.add_argument("--serial-write", action="store_true",
                    help="count the mesh file's write as serial (it overlaps only in cedar mesh)")
    ap.add_argument("--top", type=int, default=12, help="serial call paths to print")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="the cedar command line")
    a = ap.parse_args()
    if not a.command:
        ap.error("give the cedar command line")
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
