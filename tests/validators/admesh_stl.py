#!/usr/bin/python3
"""Validator (issue 12): ADMesh, the STL checker and repairer of the slicer world, judges every
binary STL cedar writes — the mesh of every 3-D example (examples/, tests/data/) as a CDR, TIR
and BIR at 4 cells per mm. In ADMesh's "Original" column: 0 disconnected facets, 0 degenerate
facets, the facet count cedar reports, and as many parts as the scene states boundary pieces
(docs/scene.md "expect": components + cavities); ADMesh fixes nothing (0 edges fixed, facets
removed, added or reversed, backwards edges, normals fixed); its volume is cedar's to 1 %
(ADMesh sums in float32; numpy_stl_reads_stl.py and vtk_reads_meshes.py check the volume to
1e-5). It must bite: the same STL with one facet removed shows disconnected facets.

usage: admesh_stl.py CEDAR SOURCE_DIR WORK_DIR MESHES_DIR
Exit 77 when admesh is absent.
"""
import os
import re
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from validator_common import Run, boundary_pieces, drop_last_stl_facet, skip  # noqa: E402

if shutil.which("admesh") is None:
    skip("admesh is absent; install the Debian package admesh")


def admesh(path):
    """ADMesh's report of `path`: {field: original value} for the facet status table and the
    processing statistics, plus 'volume'."""
    r = subprocess.run(["admesh", path], capture_output=True, text=True)
    if r.returncode != 0:
        return {"error": r.stderr.strip() or r.stdout.strip()}
    out = {}
    for line in r.stdout.splitlines():
        m = re.match(r"^([A-Za-z][A-Za-z0-9 ]*?)\s*:\s*(-?\d+)\b", line)
        if m:
            out[m.group(1).strip()] = int(m.group(2))
        m = re.search(r"Volume\s*:\s*(-?[0-9.eE+-]+)", line)
        if m:
            out["volume"] = float(m.group(1))
    return out


run = Run("admesh_stl.py")
zero_fields = ("Total disconnected facets", "Degenerate facets", "Edges fixed", "Facets removed",
               "Facets added", "Facets reversed", "Backwards edges", "Normals fixed")
meshes = run.meshes([".stl"])
for m in meshes:
    name = os.path.basename(m["file"])
    report = admesh(m["file"])
    run.check("error" not in report, f"{name}: admesh failed: {report.get('error')}")
    if "error" in report:
        continue
    for field in zero_fields:
        run.check(report.get(field) == 0, f"{name}: admesh {field} = {report.get(field)}, not 0")
    run.check(report.get("Number of facets") == m["report"]["simplices"],
              f"{name}: admesh counts {report.get('Number of facets')} facets, cedar wrote "
              f"{m['report']['simplices']}")
    pieces = boundary_pieces(m["expect"])
    run.check(report.get("Number of parts") == pieces,
              f"{name}: admesh finds {report.get('Number of parts')} parts, the scene states "
              f"{pieces} ({m['expect']})")
    volume = m["report"]["volume"]
    # ADMesh sums the facets' volumes in float32: over 10^5 facets that is good to ~1e-3.
    run.check(abs(report.get("volume", 0) - volume) <= 1e-2 * abs(volume),
              f"{name}: admesh volume {report.get('volume')}, cedar's {volume}")

# The validator bites: one facet removed leaves a hole whose 3 neighbours have a free edge.
holed = run.path("holed.stl")
drop_last_stl_facet(meshes[0]["file"], holed)
report = admesh(holed)
run.check(report.get("Total disconnected facets", 0) > 0,
          f"admesh does not see the hole of {holed}: {report}")

run.finish(f"admesh_stl: {len(meshes)} STL files and one with a facet removed")
