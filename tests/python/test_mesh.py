"""cedar.to_mesh equals `cedar mesh`: the same vertices and faces as the OBJ the CLI writes
(OBJ keeps the shortest decimals that read back exactly, so the comparison is exact), and
write_mesh writes the same STL bytes as `cedar mesh -o x.stl`."""

import json

import numpy as np
import pytest

import cedar


def read_obj(path, n):
    vertices, faces = [], []
    for line in path.read_text().splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "v":
            vertices.append([float(x) for x in words[1:1 + n]])
        elif words[0] in ("f", "l"):
            faces.append([int(x.split("/")[0]) - 1 for x in words[1:]])
    return np.array(vertices, dtype=float), np.array(faces, dtype=np.int64)


@pytest.mark.parametrize("scene,kind,res", [
    ("bracket.json", "cdr", 1),
    ("bracket.json", "bir", 1),
    ("ball.json", "tir", 1),
    ("disk.json", "cdr", 2),
])
def test_to_mesh_equals_cedar_mesh(cli, examples, tmp_path, scene, kind, res):
    image_path = tmp_path / "k.cedar"
    cli("make", examples / scene, "-o", image_path, "--res", res, "--kind", kind)
    image = cedar.read(str(image_path))
    vertices, faces = cedar.to_mesh(image)
    n = image.n
    assert vertices.dtype == np.float64 and vertices.shape[1] == n
    assert faces.dtype == np.int64 and faces.shape[1] == n and len(faces) > 0
    obj = tmp_path / "cli.obj"
    cli("mesh", image_path, "-o", obj)
    v_cli, f_cli = read_obj(obj, n)
    np.testing.assert_array_equal(vertices, v_cli)
    np.testing.assert_array_equal(faces, f_cli)
    if n == 3:
        stl_cli, stl_mine = tmp_path / "cli.stl", tmp_path / "mine.stl"
        cli("mesh", image_path, "-o", stl_cli)
        cedar.write_mesh(str(stl_mine), vertices, faces)
        assert stl_mine.read_bytes() == stl_cli.read_bytes()
        # The STL's triangles are the vertices the faces index (float32).
        tri = np.frombuffer(stl_cli.read_bytes()[84:], dtype=np.dtype(
            [("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")]))
        np.testing.assert_array_equal(tri["v"], vertices[faces].astype(np.float32))


def test_write_mesh_reads_back_and_checks_indices(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    path = tmp_path / "t.obj"
    cedar.write_mesh(str(path), v.T.copy().T, np.asfortranarray(f))  # strided inputs
    v2, f2 = read_obj(path, 3)
    np.testing.assert_array_equal(v2, v)
    np.testing.assert_array_equal(f2, f)
    bad = f.copy()
    bad[2, 1] = 4
    with pytest.raises(cedar.Error, match=r"faces\[2, 1\]: vertex index 4 is not in 0..3"):
        cedar.write_mesh(str(tmp_path / "bad.obj"), v, bad)
    assert not (tmp_path / "bad.obj").exists()
    with pytest.raises(cedar.Error, match="extension|format"):
        cedar.write_mesh(str(tmp_path / "t.xyz"), v, f)


def test_to_mesh_refuses_a_thin_band(examples):
    thin = cedar.make(str(examples / "ball.json"), res=1, delta=1.0)  # δ = σ < σ√3
    with pytest.raises(cedar.Error, match="delta"):
        cedar.to_mesh(thin)
    vertices, faces = cedar.to_mesh(thin, allow_thin_band=True)
    assert len(faces) > 0


def test_adaptive_to_mesh_equals_cedar_mesh_adaptive(cli, examples, tmp_path):
    """Issue 14: adaptive=True is `cedar mesh --adaptive` (same vertices and faces), with fewer
    triangles than the plain mesh; max_error is passed through; other images are refused."""
    image_path = tmp_path / "k.cedar"
    cli("make", examples / "ball.json", "-o", image_path, "--res", 1)
    image = cedar.read(str(image_path))
    plain_vertices, plain_faces = cedar.to_mesh(image)
    vertices, faces = cedar.to_mesh(image, adaptive=True)
    assert 0 < len(faces) < len(plain_faces)
    obj = tmp_path / "cli.obj"
    cli("mesh", image_path, "-o", obj, "--adaptive")
    v_cli, f_cli = read_obj(obj, 3)
    np.testing.assert_array_equal(vertices, v_cli)
    np.testing.assert_array_equal(faces, f_cli)
    _, tighter = cedar.to_mesh(image, adaptive=True, max_error=1e-9)  # nothing can change
    np.testing.assert_array_equal(tighter, plain_faces)
    bir_path = tmp_path / "b.cedar"
    cli("make", examples / "ball.json", "-o", bir_path, "--res", 1, "--kind", "bir")
    with pytest.raises(cedar.Error, match="adaptive=True needs a 3-D CDR"):
        cedar.to_mesh(cedar.read(str(bir_path)), adaptive=True)


def test_adaptive_mesh_reports_the_coarse_start(cli, examples, tmp_path):
    """Issue 14: cedar.adaptive_mesh gives the mesh of to_mesh(adaptive=True) and what the mesher
    did, with the keys `cedar mesh --adaptive --json` prints: coarse_start (the factor k of the
    coarse lattice the collapses began from) equals the CLI's, for the test ball at 1/sigma = 4
    (a coarse start, k > 1) and with a max_error no coarse mesh meets (1: the plain mesh)."""
    image_path = tmp_path / "k.cedar"
    cli("make", examples / "ball.json", "-o", image_path, "--res", 4)
    image = cedar.read(str(image_path))
    got = cedar.adaptive_mesh(image)
    vertices, faces = cedar.to_mesh(image, adaptive=True)
    np.testing.assert_array_equal(got["vertices"], vertices)
    np.testing.assert_array_equal(got["faces"], faces)
    report = json.loads(
        cli("mesh", image_path, "-o", tmp_path / "a.stl", "--adaptive", "--json").stdout)
    assert got["coarse_start"] == report["coarse_start"]
    assert got["coarse_start"] > 1
    assert got["plain_triangles"] == report["plain_triangles"]
    assert got["max_error"] == report["max_error"]
    assert 0 < got["coarse_triangles"] < got["plain_triangles"]
    assert got["collapses"] > 0
    small_path = tmp_path / "s.cedar"
    cli("make", examples / "ball.json", "-o", small_path, "--res", 1)
    tight = cedar.adaptive_mesh(cedar.read(str(small_path)), max_error=1e-6)
    assert tight["coarse_start"] == 1
    assert tight["coarse_splits"] == 0
    _, plain_faces = cedar.to_mesh(cedar.read(str(small_path)))
    np.testing.assert_array_equal(tight["faces"], plain_faces)  # nothing can change
    bir_path = tmp_path / "b.cedar"
    cli("make", examples / "ball.json", "-o", bir_path, "--res", 1, "--kind", "bir")
    with pytest.raises(cedar.Error, match="adaptive_mesh needs a 3-D CDR"):
        cedar.adaptive_mesh(cedar.read(str(bir_path)))
