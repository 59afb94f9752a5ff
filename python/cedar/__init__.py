"""cedar: certified clipped signed distance images of shapes.

A CDR holds, in every cell, the signed distance from the cell centre to the shape's boundary,
clipped to +-delta and quantised to integers -m..m; every value is a certified lower bound.
This package is the C++ library's pipeline with numpy arrays in and out (docs/python.md):

    import cedar
    scene = cedar.load_scene("examples/bracket.json")
    cdr = cedar.make(scene, res=2)               # an Image: kind "cdr", shape (z, y, x)
    report = cedar.check(cdr, scene)             # the dict of `cedar check --json`
    vertices, faces = cedar.to_mesh(cdr)         # (V, 3) float64, (F, 3) int64
    cedar.write_mesh("bracket.stl", vertices, faces)
    part = cedar.make("part.stl", sigma=0.5)       # a mesh file, as `cedar make part.stl`
    hollow = cedar.shell(part, thickness=2)      # operations: unite, intersect, subtract, ...
    layers = cedar.slice_layers(hollow, layer=0.2)  # dicts with z, contours, bound

Axis order: image arrays are numpy C order with the axes reversed (values()[k, j, i] is cell
(i, j, k)); points, origins and vertices are (x, y, z), as in scene files. Errors raise
cedar.Error (a RuntimeError) with cedar's message.
"""

from ._cedar import (  # noqa: F401  (the public names)
    Error,
    Image,
    Scene,
    __version__,
    adaptive_mesh,
    check,
    complement,
    contours,
    have_lib3mf,
    intersect,
    load_scene,
    make,
    make_from_mesh,
    mesh_bound,
    offset,
    read,
    read_region,
    read_mesh,
    scene_from_json,
    shell,
    slice,
    slice_layers,
    subtract,
    to_mesh,
    unite,
    write_mesh,
)

Error.__module__ = "cedar"
Image.__module__ = "cedar"
Scene.__module__ = "cedar"

__all__ = [
    "Error",
    "Image",
    "Scene",
    "__version__",
    "adaptive_mesh",
    "check",
    "complement",
    "contours",
    "have_lib3mf",
    "intersect",
    "load_scene",
    "make",
    "make_from_mesh",
    "mesh_bound",
    "offset",
    "read",
    "read_mesh",
    "scene_from_json",
    "shell",
    "slice",
    "slice_layers",
    "subtract",
    "to_mesh",
    "unite",
    "write_mesh",
]
