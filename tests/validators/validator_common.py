"""Shared by the Python validator tests (tests/validators/*.py, run with /usr/bin/python3 by
ctest, label "validators"): running cedar, the example scenes and what each says it is
(docs/scene.md "expect"), the meshes cedar writes of them, and the exit codes.

Every validator script takes: CEDAR SOURCE_DIR WORK_DIR MESHES_DIR, exits 0 when every check
passes, 1 when one fails, and 77 (ctest's SKIP_RETURN_CODE) with a "SKIP: ..." line only when its
tool is absent. MESHES_DIR holds the images and meshes that make_meshes.py (the ctest fixture
validators.make_meshes) writes once for all of them, listed in MESHES_DIR/meshes.json.
"""
import glob
import json
import os
import shutil
import subprocess
import sys


def skip(why):
    print(f"SKIP: {why}")
    sys.exit(77)


class Run:
    """The command line (CEDAR SOURCE_DIR WORK_DIR MESHES_DIR), a clean work directory and the
    failures."""

    def __init__(self, usage):
        if len(sys.argv) != 5:
            sys.exit(f"usage: {usage} CEDAR SOURCE_DIR WORK_DIR MESHES_DIR")
        self.cedar, self.source, self.work, self.meshes_dir = sys.argv[1:5]
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)
        self.failures = []
        self.checked = 0

    def path(self, name):
        return os.path.join(self.work, name)

    def cedar_run(self, *args):
        """Runs cedar; its failure ends the test (exit 1) with cedar's message."""
        r = subprocess.run([self.cedar, *args], capture_output=True, text=True)
        if r.returncode != 0:
            print(f"FAIL: cedar {' '.join(args)} exited {r.returncode}: {r.stderr.strip()}")
            sys.exit(1)
        return r.stdout

    def check(self, cond, what):
        self.checked += 1
        if not cond:
            self.failures.append(what)
            print("FAIL:", what)

    def finish(self, summary):
        print(f"{summary}: {self.checked} checks, {len(self.failures)} failures")
        sys.exit(1 if self.failures else 0)

    def scenes(self):
        """(path, dimension, expect) of every scene of examples/ and tests/data/."""
        out = []
        for pattern in ("examples/*.json", "tests/data/*.json"):
            for path in sorted(glob.glob(os.path.join(self.source, pattern))):
                scene = json.load(open(path))
                out.append((path, scene["dimension"], scene.get("expect")))
        return out

    def make_meshes(self):
        """Writes the images and meshes of every scene into the work directory: a CDR, TIR and
        BIR at 4 cells per mm (the test scenes' tight domains need that much), each meshed to
        .stl .ply .obj (3-D) or .svg, .svg with --grid, .ply .obj (2-D); and meshes.json, a list
        of {file, image, scene, kind, dimension, expect, report} with report = `cedar mesh
        --json`."""
        out = []
        for scene, dimension, expect in self.scenes():
            if dimension not in (2, 3):
                continue
            stem = os.path.splitext(os.path.basename(scene))[0]
            for kind in ("cdr", "tir", "bir"):
                image = self.path(f"{stem}_{kind}.cedar")
                self.cedar_run("make", scene, "--res", "4", "--kind", kind, "-o", image)
                outputs = ((".stl", ()), (".ply", ()), (".obj", ())) if dimension == 3 else \
                    ((".svg", ()), ("_grid.svg", ("--grid",)), (".ply", ()), (".obj", ()))
                for suffix, options in outputs:
                    mesh = self.path(f"{stem}_{kind}{suffix}")
                    report = json.loads(self.cedar_run("mesh", image, "-o", mesh, "--json",
                                                       *options))
                    out.append({"file": mesh, "image": image, "scene": scene, "kind": kind,
                                "dimension": dimension, "expect": expect, "report": report})
        json.dump(out, open(self.path("meshes.json"), "w"), indent=1)
        return out

    def meshes(self, extensions, kinds=("cdr", "tir", "bir")):
        """The fixture's meshes (make_meshes) whose file ends with one of `extensions`."""
        listed = json.load(open(os.path.join(self.meshes_dir, "meshes.json")))
        return [m for m in listed
                if m["kind"] in kinds and any(m["file"].endswith(e) for e in extensions)]


def boundary_pieces(expect):
    """The number of connected pieces of the boundary the scene states: components + cavities."""
    return expect["components"] + expect.get("cavities", 0)


def drop_last_stl_facet(src, dst):
    """A copy of binary STL `src` without its last facet (header count fixed): a mesh with a
    hole, which every validator must reject."""
    data = bytearray(open(src, "rb").read())
    count = int.from_bytes(data[80:84], "little")
    data[80:84] = (count - 1).to_bytes(4, "little")
    open(dst, "wb").write(bytes(data[:84 + 50 * (count - 1)]))
