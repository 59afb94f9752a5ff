#!/usr/bin/python3
"""bench/amdahl_profile.py --sched's split (issue 19) on a hand-made scheduler record whose answer
is worked out by hand below: which CPU time ran while one / two threads of the process wanted a
CPU, and how long none did.

Process 100 (threads 100 and 101); another process's lines (pid 200) must be ignored.
  thread 100: runs 0–1, 1–5 (switched out still runnable at 1, back at once), sleeps 5–6 (woken
              at 6), runs 6–7.
  thread 101: runs 1–3, preempted 3–3.9 (left the CPU in state W: still wanting it), runs
              3.9–4.0, then sleeps for good.
Wanting: 0–1 one, 1–4 two, 4–5 one, 5–6 none, 6–7 one. So CPU with one wanting: [0,1] + [4,5] +
[6,7] = 3.0 s; with two: thread 100's [1,4] 3.0 + thread 101's [1,3] 2.0 + [3.9,4] 0.1 = 5.1 s;
asleep 1.0 s; on 2 quiet cores 3.0 + 5.1 / 2 + 1.0 = 6.55 s.
"""
import importlib.util
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "amdahl_profile", os.path.join(here, "..", "..", "bench", "amdahl_profile.py"))
amdahl = importlib.util.module_from_spec(spec)
spec.loader.exec_module(amdahl)

# time [cpu] comm[tid(/pid)] wait delay run (ms) state, at each switch-out; times from 50 s.
RECORD = """\
           time    cpu  task name                       wait time  sch delay   run time  state
                        [tid/pid]                          (msec)     (msec)     (msec)
--------------- ------  ------------------------------  ---------  ---------  ---------  -----
     51.000000 [0000]  cedar[100]                           0.000      0.000   1000.000      R
     51.500000 [0001]  other[200]                           0.000      0.000    500.000      R
     53.000000 [0001]  cedar[101/100]                       0.000      0.000   2000.000      W
     54.000000 [0001]  cedar[101/100]                     900.000      0.000    100.000      S
     55.000000 [0000]  cedar[100]                           0.000      0.000   4000.000      S
     56.500000 [0001]  other[200]                        5000.000      0.000    500.000      S
     57.000000 [0000]  cedar[100]                        1000.000      0.000   1000.000      X
"""


def close(x, y):
    return abs(x - y) < 1e-9


def main():
    cpu, asleep, span, line_cpu, line_sleep = amdahl.sched_split(RECORD, 100, 2, 1.0)
    failures = []
    for what, got, want in [("cpu with 1 wanting", cpu[1], 3.0), ("cpu with 2", cpu[2], 5.1),
                            ("asleep", asleep, 1.0), ("span", span, 7.0),
                            ("predicted T2", cpu[1] + cpu[2] / 2 + asleep, 6.55),
                            ("second 2's cpu with 2", line_cpu[2][2], 2.0),
                            ("second 3's cpu with 2", line_cpu[3][2], 1.1),
                            ("second 4's cpu with 1", line_cpu[4][1], 1.0),
                            ("second 5's sleep", line_sleep[5], 1.0)]:
        if not close(got, want):
            failures.append(f"{what}: {got} (expected {want})")
    # On one "core" (T = 1) every stretch is serial: CPU 8.1 s in all.
    one = amdahl.sched_split(RECORD, 100, 1, 0)[0]
    if not close(one[1], 8.1) or len(one) != 1:
        failures.append(f"T = 1: {dict(one)} (expected {{1: 8.1}})")
    if amdahl.sched_split(RECORD, 300, 2, 0) is not None:
        failures.append("a pid without events gave a split")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
