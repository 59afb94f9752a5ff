#!/usr/bin/python3
"""Validator (issue 12): numpy-stl (Debian's python3-stl), the STL library of Python users, loads
every binary STL cedar writes — the CDR, TIR and BIR meshes of every 3-D example at 4 cells per
mm — with cedar's facet count, its get_mass_properties() volume equal to cedar's, and every
stored facet normal a unit vector along the facet's right-hand winding (the STL convention
cedar's mesh.hpp promises). It must bite: an STL with one facet's winding reversed (its stored
normal kept) is caught by the same normal check, and one with a facet removed by the count.

numpy-stl's own is_closed() is not used: it tests whether the float32 sum of the facets' cross
products is >= 1e-4 on some axis (one-sided, in float32), which rounding alone exceeds on meshes
of ~10^5 facets that are closed exactly (summed in float64 the same products give 0), and which
a mesh with a hole passes when its sum is negative.

usage: numpy_stl_reads_stl.py CEDAR SOURCE_DIR WORK_DIR MESHES_DIR
Exit 77 when python3-stl is absent.
"""
import logging
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from validator_common import Run, drop_last_stl_facet, skip  # noqa: E402

try:
    import numpy
    from stl import mesh as stl_mesh
except ImportError as e:
    skip(f"numpy-stl is absent ({e}); install python3-stl")

logging.getLogger("stl").setLevel(logging.ERROR)  # get_mass_properties() calls is_closed()


def read(path):
    # calculate_normals=False keeps the normals stored in the file.
    return stl_mesh.Mesh.from_file(path, calculate_normals=False)


def bad_normals(m):
    """Facets whose stored normal is not the unit normal of their winding (to float32)."""
    v = m.vectors.astype(numpy.float64)
    cross = numpy.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    unit = cross / numpy.linalg.norm(cross, axis=1)[:, None]
    stored = m.normals.astype(numpy.float64)
    return int(numpy.count_nonzero(numpy.einsum("ij,ij->i", unit, stored) < 1 - 1e-4) +
               numpy.count_nonzero(numpy.abs(numpy.linalg.norm(stored, axis=1) - 1) > 1e-5))


run = Run("numpy_stl_reads_stl.py")
meshes = run.meshes([".stl"])
for m in meshes:
    name, report = os.path.basename(m["file"]), m["report"]
    s = read(m["file"])
    run.check(len(s.vectors) == report["simplices"],
              f"{name}: numpy-stl reads {len(s.vectors)} facets, cedar wrote {report['simplices']}")
    run.check(bad_normals(s) == 0, f"{name}: {bad_normals(s)} facet normals disagree with winding")
    v = float(stl_mesh.Mesh.from_file(m["file"]).get_mass_properties()[0])
    run.check(abs(v - report["volume"]) <= 1e-5 * abs(report["volume"]),
              f"{name}: numpy-stl's volume {v}, cedar's {report['volume']}")

# The checks bite: a reversed facet, and a removed one.
first = meshes[0]["file"]
s = read(first)
s.vectors[0] = s.vectors[0][::-1].copy()
flipped = run.path("flipped.stl")
s.save(flipped, mode=stl_mesh.stl.Mode.BINARY, update_normals=False)
run.check(bad_normals(read(flipped)) == 1,
          f"the normal check misses the reversed facet of {flipped}")
holed = run.path("holed.stl")
drop_last_stl_facet(first, holed)
run.check(len(read(holed).vectors) == meshes[0]["report"]["simplices"] - 1,
          f"numpy-stl does not read {holed} as one facet short")

run.finish(f"numpy_stl_reads_stl: {len(meshes)} STL files, one with a reversed facet, one with a "
           "facet removed")
