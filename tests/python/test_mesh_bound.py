"""cedar.mesh_bound (issue 14, docs/mesh_bound.md) equals `cedar mesh --certify --json`: the same
keys and the same values (eps' included) for the same CDR and mesh; every vertex of the test ball's mesh is within
the bound of the exact sphere; a vertex pushed 3 sigma out raises the bound past 3 sigma; and bad
input raises cedar.Error naming the problem."""

import json

import numpy as np
import pytest

import cedar

KEYS = ["hausdorff_bound", "hausdorff_bound_reverse", "separates", "min_angle_p1", "triangles"]


def test_mesh_bound_equals_cedar_mesh_certify(cli, examples, tmp_path):
    image_path = tmp_path / "ball.cedar"
    cli("make", examples / "ball.json", "-o", image_path, "--res", 2)
    cdr = cedar.read(str(image_path))
    mesh = cedar.to_mesh(cdr)
    got = cedar.mesh_bound(cdr, mesh)
    assert sorted(got) == sorted(KEYS)
    printed = json.loads(cli("mesh", image_path, "-o", tmp_path / "b.ply", "--certify",
                             "--json").stdout)
    for key in KEYS:
        assert got[key] == printed[key], key
    # eps' (docs/mesh_bound.md "The reverse side"): proven for the plain mesh (its exact check
    # against the sphere is MeshBound.ReverseBoundOnTheTestBall); about 0.6 sigma at b = 8.
    assert got["hausdorff_bound_reverse"] is not None
    assert 0 < got["hausdorff_bound_reverse"] < 0.5
    assert got["triangles"] == len(mesh[1])
    # The exact sphere: centre (8, 8, 8), radius 5.
    vertices = mesh[0]
    distance = np.abs(np.linalg.norm(vertices - 8.0, axis=1) - 5.0)
    assert distance.max() <= got["hausdorff_bound"]
    assert got["hausdorff_bound"] < 0.25  # about 0.22 sigma at sigma = 0.5, b = 8
    assert cedar.mesh_bound(cdr, mesh, threads=1) == got


def test_a_displaced_vertex_raises_the_bound(examples):
    cdr = cedar.make(cedar.load_scene(str(examples / "ball.json")), res=2)
    vertices, faces = cedar.to_mesh(cdr)
    radius = np.linalg.norm(vertices - 8.0, axis=1)
    k = int(np.argmax(radius))
    pushed = vertices.copy()
    pushed[k] = 8.0 + (pushed[k] - 8.0) * (radius[k] + 1.5) / radius[k]  # 3 sigma out
    assert cedar.mesh_bound(cdr, (pushed, faces))["hausdorff_bound"] >= 1.5


def test_bad_input(examples):
    cdr = cedar.make(cedar.load_scene(str(examples / "ball.json")), res=1)
    vertices, faces = cedar.to_mesh(cdr)
    bad = faces.copy()
    bad[2, 1] = len(vertices)
    with pytest.raises(cedar.Error, match=r"faces\[2, 1\]"):
        cedar.mesh_bound(cdr, (vertices, bad))
    with pytest.raises(cedar.Error, match="shape"):
        cedar.mesh_bound(cdr, (vertices[:, :2], faces))
    tir = cedar.make(cedar.load_scene(str(examples / "ball.json")), res=1, kind="tir")
    with pytest.raises(cedar.Error, match="needs a 3-D CDR"):
        cedar.mesh_bound(tir, (vertices, faces))
