#!/usr/bin/python3
"""Validator (issue 12): VTK's own mesh readers (vtkSTLReader, vtkPLYReader, vtkOBJReader, as
ParaView uses them) load every mesh file cedar writes — the CDR, TIR and BIR meshes of every
example at 4 cells per mm — with cedar's counts: points (PLY, OBJ; the STL reader merges equal
points), triangles (3-D) or segments (2-D OBJ), connected regions
(vtkPolyDataConnectivityFilter) equal to the boundary pieces the scene states (docs/scene.md
"expect": components + cavities), no boundary edge and no non-manifold edge (vtkFeatureEdges; in
the STLs of BIR and TIR meshes, whose duplicated vertices VTK's STL reader merges, non-manifold
edges are counted, not failed), and vtkMassProperties' volume equal to cedar's. VTK's PLY reader
reads faces only: of a 2-D PLY (an "edge" element) it loads the points, which are compared. It
must bite: a PLY with one face removed shows boundary edges.

usage: vtk_reads_meshes.py CEDAR SOURCE_DIR WORK_DIR MESHES_DIR
Exit 77 when VTK's python module is absent.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from validator_common import Run, boundary_pieces, skip  # noqa: E402

try:
    from vtkmodules.vtkFiltersCore import vtkFeatureEdges, vtkMassProperties
    from vtkmodules.vtkFiltersCore import vtkPolyDataConnectivityFilter
    from vtkmodules.vtkIOGeometry import vtkOBJReader, vtkSTLReader
    from vtkmodules.vtkIOPLY import vtkPLYReader
except ImportError as e:
    skip(f"the vtk python module is absent ({e}); install python3-vtk9")

READERS = {".stl": vtkSTLReader, ".ply": vtkPLYReader, ".obj": vtkOBJReader}


def read(path):
    reader = READERS[os.path.splitext(path)[1]]()
    reader.SetFileName(path)
    reader.Update()
    return reader.GetOutput()


def regions(poly):
    f = vtkPolyDataConnectivityFilter()
    f.SetInputData(poly)
    f.SetExtractionModeToAllRegions()
    f.Update()
    return f.GetNumberOfExtractedRegions()


def edges(poly, boundary):
    """The edges used by one face (boundary) or by more than two (not boundary: non-manifold)."""
    f = vtkFeatureEdges()
    f.SetInputData(poly)
    f.SetBoundaryEdges(boundary)
    f.SetNonManifoldEdges(not boundary)
    f.FeatureEdgesOff()
    f.ManifoldEdgesOff()
    f.Update()
    return f.GetOutput().GetNumberOfCells()


def volume(poly):
    m = vtkMassProperties()
    m.SetInputData(poly)
    m.Update()
    return m.GetVolume()


run = Run("vtk_reads_meshes.py")
meshes = run.meshes([".stl", ".ply", ".obj"])
for m in meshes:
    name, report, ext = os.path.basename(m["file"]), m["report"], os.path.splitext(m["file"])[1]
    poly = read(m["file"])
    if ext != ".stl":
        run.check(poly.GetNumberOfPoints() == report["vertices"],
                  f"{name}: VTK reads {poly.GetNumberOfPoints()} points, cedar wrote "
                  f"{report['vertices']}")
    if m["dimension"] == 2 and ext == ".ply":
        continue  # VTK's PLY reader ignores the edge element
    cells = poly.GetNumberOfPolys() if m["dimension"] == 3 else poly.GetNumberOfLines()
    run.check(cells == report["simplices"] and poly.GetNumberOfCells() == cells,
              f"{name}: VTK reads {cells} of {poly.GetNumberOfCells()} cells as "
              f"{'triangles' if m['dimension'] == 3 else 'segments'}, cedar wrote "
              f"{report['simplices']}")
    pieces = boundary_pieces(m["expect"])
    run.check(regions(poly) == pieces,
              f"{name}: VTK finds {regions(poly)} connected regions, the scene states {pieces}")
    if m["dimension"] == 3:
        run.check(edges(poly, True) == 0, f"{name}: VTK finds {edges(poly, True)} boundary edges")
        nonmanifold = edges(poly, False)
        if ext == ".stl" and m["kind"] != "cdr":
            # Seed Alg 10 duplicates a vertex where two cells touch along an edge only
            # (src/mesh/bir_to_mesh.cpp): an indexed file keeps the copies apart, an STL cannot,
            # and VTK's STL reader merges them into a non-manifold edge. Noted, not a failure.
            print(f"note: {name}: {nonmanifold} non-manifold edges where cells touch by an edge")
        else:
            run.check(nonmanifold == 0, f"{name}: VTK finds {nonmanifold} non-manifold edges")
        v = volume(poly)
        run.check(abs(v - report["volume"]) <= 1e-5 * abs(report["volume"]),
                  f"{name}: VTK's volume {v}, cedar's {report['volume']}")

# The validator bites: the first 3-D PLY without its last face (header count fixed).
ply = next(m["file"] for m in meshes if m["file"].endswith(".ply") and m["dimension"] == 3)
data = open(ply, "rb").read()
head, _, body = data.partition(b"end_header\n")
faces = int(head.split(b"element face ")[1].split(b"\n")[0])
head = head.replace(b"element face %d\n" % faces, b"element face %d\n" % (faces - 1))
holed = run.path("holed.ply")
open(holed, "wb").write(head + b"end_header\n" + body[:-13])  # a face: uchar 3, three int32
run.check(edges(read(holed), True) == 3, f"VTK does not see the hole of {holed}")

run.finish(f"vtk_reads_meshes: {len(meshes)} mesh files and one PLY with a face removed")
