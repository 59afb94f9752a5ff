#!/usr/bin/python3
"""Real-client test (SPEC §9, include/cedar/io/vdb.hpp): OpenVDB's own python module reads cedar's
.vdb export — level-set class, voxel size sigma, background delta, every cell's value gamma*u at
the voxel index of the cell (active iff |u| < m), compared with `cedar dump FILE --json` — and a
level set made by pyopenvdb's createLevelSetSphere imports (cedar convert s.vdb -o s.cedar) into
a CDR that `cedar check --shape` finds correct for the exact ball.

usage: openvdb_reads_exports.py CEDAR SOURCE_DIR WORK_DIR
Exit 77 (ctest SKIP_RETURN_CODE) only when the pyopenvdb module is absent.
CEDAR_CLIENT_SABOTAGE=1 compares each .vdb with the dump of another bit width and checks the
sphere against a ball of radius 5.1: the test must then fail (this shows that the checks bite).
"""
import json
import os
import shutil
import struct
import subprocess
import sys

try:
    import pyopenvdb as vdb
except ImportError as e:
    print(f"SKIP: the pyopenvdb python module is absent ({e}); install python3-openvdb")
    sys.exit(77)

cedar, source, work = sys.argv[1], sys.argv[2], sys.argv[3] + "_vdb"
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
failures = []


def run(*args, ok=(0,)):
    r = subprocess.run([cedar, *args], capture_output=True, text=True)
    if r.returncode not in ok:
        sys.exit(f"cedar {' '.join(args)} failed ({r.returncode}): {r.stdout}{r.stderr}")
    return r


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def f32(x):
    return struct.unpack("f", struct.pack("f", x))[0]


for bits in ("8", "2", "16"):
    k = os.path.join(work, f"k{bits}.cedar")
    run("make", os.path.join(source, "examples", "ball.json"), "--res", "2", "--bits", bits, "-o", k)
    out = k.replace(".cedar", ".vdb")
    run("convert", k, "-o", out)
    sabotage = os.environ.get("CEDAR_CLIENT_SABOTAGE") == "1"
    # The file name, not the whole path: a work directory whose name holds the digits (wt-18)
    # must not be rewritten.
    other = {"8": "16", "2": "8", "16": "2"}[bits]
    dumped = os.path.join(work, f"k{other}.cedar") if sabotage else k
    if sabotage and not os.path.exists(dumped):
        run("make", os.path.join(source, "examples", "ball.json"), "--res", "2", "--bits",
            {"8": "16", "2": "8", "16": "2"}[bits], "-o", dumped)
    dump = json.loads(run("dump", dumped, "--json").stdout)
    grids = vdb.readAll(out)[0]
    check(len(grids) == 1, f"{out}: {len(grids)} grids")
    grid = grids[0]
    check(grid.gridClass == vdb.GridClass.LEVEL_SET, f"{out}: class {grid.gridClass}")
    check(grid.transform.voxelSize()[0] == dump["sigma"], f"{out}: voxel size {grid.transform.voxelSize()}")
    delta = dump["gamma"] * dump["m"]
    check(grid.background == f32(delta), f"{out}: background {grid.background}, delta {delta}")
    nx, ny, nz = dump["size"]
    acc = grid.getConstAccessor()
    bad = 0
    for k_ in range(nx * ny * nz):
        x, y, z = k_ % nx, (k_ // nx) % ny, k_ // (nx * ny)
        u = dump["values"][k_]
        value, active = acc.probeValue((x, y, z))
        if value != f32(dump["gamma"] * u) or active != (abs(u) < dump["m"]):
            bad += 1
    check(bad == 0, f"{out}: {bad} voxels differ from cedar dump")
    # The cell centre of cell 0 is voxel (0, 0, 0)'s world position.
    w = grid.transform.indexToWorld((0, 0, 0))
    expect = [o + dump["sigma"] / 2 for o in dump["origin"]]
    check(all(abs(w[i] - expect[i]) < 1e-12 for i in range(3)), f"{out}: voxel 0 at {w}, expected {expect}")
    # Back to .cedar: the same bytes.
    back = os.path.join(work, f"back{bits}.cedar")
    run("convert", out, "-o", back)
    check(open(back, "rb").read() == open(k, "rb").read(), f"{back}: differs from {k}")

# OpenVDB's sphere → CDR, checked against the exact ball by cedar check --shape.
sphere = vdb.createLevelSetSphere(radius=5.0, center=(8, 8, 8), voxelSize=0.25, halfWidth=3.0)
sphere.name = "sphere"
path = os.path.join(work, "sphere.vdb")
vdb.write(path, grids=[sphere])
for bits in ("8", "2"):
    cdr = os.path.join(work, f"sphere{bits}.cedar")
    run("convert", path, "-o", cdr, "--bits", bits)
    scene = os.path.join(source, "examples", "ball.json")
    if os.environ.get("CEDAR_CLIENT_SABOTAGE") == "1":
        scene = os.path.join(work, "ball51.json")
        with open(scene, "w") as f:
            json.dump({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
                       "shape": {"ball": {"center": [8, 8, 8], "radius": 5.1}}}, f)
    r = run("check", cdr, "--shape", scene, "--json", ok=(0, 1))
    report = json.loads(r.stdout)
    text = json.dumps(report)
    check(r.returncode == 0, f"{cdr}: cedar check --shape ball.json failed: {text[:600]}")

print(f"{len(failures)} failures")
sys.exit(1 if failures else 0)
