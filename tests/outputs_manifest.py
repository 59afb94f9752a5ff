#!/usr/bin/python3
"""The byte manifest (DEVELOPERS "Deterministic"): make, convert, mesh and render every example
with the cedar CLI and compare each output's sha256 with tests/data/outputs.sha256.

A change of any output byte fails this test. Change the list only on purpose, with the reason in
docs/decisions.md ("Byte manifest"), by running

    tests/outputs_manifest.py build/release/bin/cedar . --update

usage: outputs_manifest.py CEDAR REPO [WORK_DIR] [--update]
"""

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile

# Every example scene with the resolution its outputs are pinned at (small: the test runs in
# seconds) and what is made from it. 3-D scenes also go to .vdb and to meshes in every format;
# 2-D ones to .svg. Each entry: (output name, cedar arguments); "{x}" names another output.
SCENES = {
    "ball": ("examples/ball.json", 3, 4),
    "bracket": ("examples/bracket.json", 3, 4),
    "csg": ("examples/csg.json", 3, 4),
    "tolerance": ("examples/tolerance.json", 3, 4),
    "disk": ("examples/disk.json", 2, 4),
}


def steps(name, scene, n, res):
    s = [
        (f"{name}.cdr.cedar", ["make", scene, "--res", str(res), "-o", "{out}"]),
        (f"{name}.b16.cedar", ["make", scene, "--res", str(res), "--bits", "16",
                               "-o", "{out}"]),
        (f"{name}.tir.cedar", ["make", scene, "--res", str(res), "--kind", "tir", "-o", "{out}"]),
        (f"{name}.bir.cedar", ["make", scene, "--res", str(res), "--kind", "bir", "-o", "{out}"]),
        (f"{name}.cdr.nrrd", ["convert", f"{{{name}.cdr.cedar}}", "-o", "{out}"]),
        (f"{name}.dist.nrrd", ["convert", f"{{{name}.cdr.cedar}}", "--as", "distance", "--gzip",
                               "-o", "{out}"]),
        (f"{name}.cdr.mha", ["convert", f"{{{name}.cdr.cedar}}", "-o", "{out}"]),
        (f"{name}.tir.mha", ["convert", f"{{{name}.tir.cedar}}", "--gzip", "-o", "{out}"]),
        (f"{name}.refined.cedar", ["convert", f"{{{name}.cdr.cedar}}", "--to", "tir",
                                   "--refine", "2", "-o", "{out}"]),
        (f"{name}.coarse.cedar", ["convert", f"{{{name}.refined.cedar}}", "--to", "cdr",
                                  "--coarsen", "2", "-o", "{out}"]),
        (f"{name}.dilated.cedar", ["convert", f"{{{name}.tir.cedar}}", "--to", "bir",
                                   "-o", "{out}"]),
        (f"{name}.png", ["render", f"{{{name}.cdr.cedar}}", "-o", "{out}"]),
    ]
    # CDR → CDR resampling (SPEC §6.4) is not pinned yet: it fails on every example today
    # (issue 11, bug 6: the resampled surround is not ±m); the hardening work adds it here.
    if n == 3:
        s += [
            (f"{name}.vdb", ["convert", f"{{{name}.b16.cedar}}", "-o", "{out}"]),
            (f"{name}.cdr.stl", ["mesh", f"{{{name}.cdr.cedar}}", "-o", "{out}"]),
            (f"{name}.cdr.ply", ["mesh", f"{{{name}.b16.cedar}}", "-o", "{out}"]),
            (f"{name}.tir.obj", ["mesh", f"{{{name}.tir.cedar}}", "-o", "{out}"]),
            (f"{name}.bir.ply", ["mesh", f"{{{name}.bir.cedar}}", "-o", "{out}"]),
        ]
    else:
        s += [
            (f"{name}.cdr.svg", ["mesh", f"{{{name}.cdr.cedar}}", "-o", "{out}"]),
            (f"{name}.bir.svg", ["mesh", f"{{{name}.bir.cedar}}", "-o", "{out}"]),
        ]
    return s


# The capabilities added after the manifest was first written (issues 13–15, 14's adaptive
# meshes, the slices): a mesh import (scan conversion, TIR, --thicken), CSG of two frames,
# offset, shell, slices and an adaptive mesh. They run after the scenes and reuse their outputs.
def later_steps(repo):
    stl = os.path.join(repo, "examples", "bracket.stl")
    ball = os.path.join(repo, "examples", "ball.json")
    return [
        ("bracket_stl.cdr.cedar", ["make", stl, "--res", "2", "-o", "{out}"]),
        ("bracket_stl.tir.cedar", ["make", stl, "--res", "2", "--kind", "tir", "-o", "{out}"]),
        ("bracket_stl.thick.cedar", ["make", stl, "--res", "2", "--thicken", "0.5",
                                     "-o", "{out}"]),
        ("bracket_stl.cdr.ply", ["mesh", "{bracket_stl.cdr.cedar}", "-o", "{out}"]),
        ("ball_csg.union.cedar", ["csg", "union", "{ball.cdr.cedar}", "{csg.cdr.cedar}",
                                  "-o", "{out}"]),
        ("ball_csg.difference.cedar", ["csg", "difference", "{ball.cdr.cedar}",
                                       "{csg.cdr.cedar}", "-o", "{out}"]),
        ("ball.offset.cedar", ["offset", "{ball.cdr.cedar}", "--by", "0.25", "-o", "{out}"]),
        ("ball.shell.cedar", ["shell", "{ball.cdr.cedar}", "--thickness", "0.5", "-o", "{out}"]),
        ("ball.layers.svg", ["slice", "{ball.cdr.cedar}", "--layer", "0.5", "-o", "{out}"]),
        ("ball.layers.cli", ["slice", "{ball.cdr.cedar}", "--layer", "0.5", "-o", "{out}"]),
        ("ball.cdr.3mf", ["mesh", "{ball.cdr.cedar}", "-o", "{out}"]),
        ("ball2.cdr.cedar", ["make", ball, "--res", "2", "-o", "{out}"]),
        ("ball2.adaptive.stl", ["mesh", "{ball2.cdr.cedar}", "--adaptive", "-o", "{out}"]),
    ]


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def main():
    args = [a for a in sys.argv[1:] if a != "--update"]
    update = "--update" in sys.argv[1:]
    if len(args) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    cedar, repo = os.path.abspath(args[0]), os.path.abspath(args[1])
    work = args[2] if len(args) > 2 else tempfile.mkdtemp(prefix="cedar-manifest-")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    manifest_path = os.path.join(repo, "tests", "data", "outputs.sha256")

    produced = {}
    todo = [step for name, (scene, n, res) in SCENES.items()
            for step in steps(name, os.path.join(repo, scene), n, res)] + later_steps(repo)
    for out, cmd in todo:
        path = os.path.join(work, out)
        argv = [cedar] + [a.replace("{out}", path) for a in cmd]
        argv = [os.path.join(work, a[1:-1]) if a.startswith("{") and a.endswith("}") else a
                for a in argv]
        r = subprocess.run(argv, capture_output=True, text=True)
        if r.returncode != 0:
            print(f"FAILED: {' '.join(argv)}\n{r.stdout}{r.stderr}", file=sys.stderr)
            return 1
        # .mhd would write a second file; .vdb, .nrrd, .mha, meshes and .cedar are one file.
        produced[out] = sha256(path)

    lines = [f"{digest}  {name}\n" for name, digest in sorted(produced.items())]
    if update:
        os.makedirs(os.path.dirname(manifest_path), exist_ok=True)
        with open(manifest_path, "w") as f:
            f.writelines(lines)
        print(f"wrote {manifest_path}: {len(lines)} outputs")
        return 0

    expected = {}
    with open(manifest_path) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                digest, name = line.split()
                expected[name] = digest
    bad = 0
    for name in sorted(set(expected) | set(produced)):
        if name not in produced:
            print(f"missing output: {name} (in the manifest, not produced)")
            bad += 1
        elif name not in expected:
            print(f"new output: {name} {produced[name]} (not in the manifest)")
            bad += 1
        elif expected[name] != produced[name]:
            print(f"changed bytes: {name}: expected {expected[name]}, got {produced[name]}")
            bad += 1
    print(f"{len(produced)} outputs, {bad} differ from {manifest_path}")
    if bad:
        print("If the change is on purpose, rerun with --update and give the reason in "
              "docs/decisions.md (\"Byte manifest\").")
    if len(args) <= 2:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
