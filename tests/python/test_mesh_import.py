"""Meshes in (issue 13): cedar.make of a mesh file writes the same bytes as `cedar make MESH`,
cedar.make_from_mesh of the same arrays the same image again, cedar.read_mesh gives the arrays
the file holds; and the images are checked cell by cell against the exact signed distance of the
box the mesh bounds (an oracle independent of cedar)."""

import itertools
import json

import numpy as np
import pytest

import cedar

# A box whose corners are exact in float32 (STL and PLY store float32) and off the cell lattice.
LO = np.array([1.25, 0.75, 1.5])
HI = np.array([3.5, 2.625, 3.25])


def box_mesh(lo=LO, hi=HI):
    """The 12 triangles of the box, oriented outward (each normal points away from the centre)."""
    corners = np.array([[(hi if (k >> i) & 1 else lo)[i] for i in range(3)] for k in range(8)])
    centre = (lo + hi) / 2
    faces = []
    for axis, side in itertools.product(range(3), (0, 1)):
        quad = [k for k in range(8) if (k >> axis) & 1 == side]  # 4 corners, bit order
        a, b, c, d = quad  # a b / c d in the face's other two bits: a-b-d-c is the cycle
        for tri in ([a, b, d], [a, d, c]):
            v = corners[tri]
            normal = np.cross(v[1] - v[0], v[2] - v[0])
            if np.dot(normal, v.mean(axis=0) - centre) < 0:
                tri = [tri[0], tri[2], tri[1]]
            faces.append(tri)
    return corners, np.array(faces, dtype=np.int64)


def box_distance(points, lo=LO, hi=HI):
    """The exact signed distance to the box (negative inside)."""
    c, h = (lo + hi) / 2, (hi - lo) / 2
    q = np.abs(points - c) - h
    outside = np.linalg.norm(np.maximum(q, 0), axis=-1)
    inside = np.minimum(q.max(axis=-1), 0)
    return outside + inside


def centres(image):
    """World centres of the cells, shape image.shape + (3,), in (x, y, z)."""
    nz, ny, nx = image.shape
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    o = np.array(image.origin)
    return o + image.sigma * (np.stack([i, j, k], axis=-1) + 0.5)


@pytest.fixture(scope="module")
def box_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("box")
    v, f = box_mesh()
    exts = [".stl", ".obj", ".ply"] + ([".3mf"] if cedar.have_lib3mf else [])
    for ext in exts:
        cedar.write_mesh(str(d / f"box{ext}"), v, f)
    return d, exts


@pytest.mark.parametrize("kind,options,flags", [
    ("cdr", {}, []),
    ("cdr", {"delta": 0.75, "bits": 6}, ["--delta", 0.75, "--bits", 6]),
    ("tir", {}, []),
    ("bir", {}, []),
    ("cdr", {"domain": [0, 0, 0, 5, 4, 5]}, ["--domain", "0,0,0,5,4,5"]),
])
def test_make_mesh_file_equals_cedar_make(box_files, cli, tmp_path, kind, options, flags):
    d, exts = box_files
    for ext in exts:
        mesh = d / f"box{ext}"
        theirs, mine = tmp_path / f"cli{ext}.cedar", tmp_path / f"mine{ext}.cedar"
        cli("make", mesh, "-o", theirs, "--res", 4, "--kind", kind, *flags)
        image = cedar.make(str(mesh), res=4, kind=kind, **options)
        assert image.kind == kind and image.n == 3
        image.write(str(mine))
        assert mine.read_bytes() == theirs.read_bytes(), ext
        assert image.stats["triangles"] == 12
        assert image.stats["unproven_cells"] >= 0


def test_make_from_mesh_equals_the_file(box_files, tmp_path):
    d, _ = box_files
    v, f = box_mesh()
    from_file = cedar.make(str(d / "box.obj"), sigma=0.25, delta=0.5)
    # Strided and differently typed inputs are read in their logical order.
    from_arrays = cedar.make_from_mesh(np.asfortranarray(v), f.astype(np.int32).T.copy().T,
                                       sigma=0.25, delta=0.5)
    a, b = tmp_path / "a.cedar", tmp_path / "b.cedar"
    from_file.write(str(a))
    from_arrays.write(str(b))
    assert a.read_bytes() == b.read_bytes()
    assert from_arrays.stats == from_file.stats
    for threads in (1, 3):
        c = tmp_path / f"t{threads}.cedar"
        cedar.make_from_mesh(v, f, sigma=0.25, delta=0.5, threads=threads).write(str(c))
        assert c.read_bytes() == a.read_bytes()


@pytest.mark.parametrize("res,delta", [(4, None), (8, 0.5), (5, 1.0)])
def test_mesh_cdr_against_the_exact_box_distance(res, delta):
    """Cell by cell: every claim is a lower bound of the exact distance with its sign (SPEC §4),
    and the cells farther than δ + γ from the surface (by the exact distance) are saturated."""
    v, f = box_mesh()
    image = cedar.make_from_mesh(v, f, res=res, delta=delta)
    u = image.values()
    exact = box_distance(centres(image))
    claimed = image.distances()  # sign(u)·γ(|u| − ½), rounded down in magnitude
    claims = u != 0
    assert claims.mean() > 0.5
    assert np.all(np.sign(u[claims]) == np.sign(exact[claims])), "a claim of the wrong side"
    over = np.abs(claimed[claims]) - np.abs(exact[claims])
    assert over.max() <= 1e-12, f"over-claim by {over.max()}"
    far = np.abs(exact) >= image.delta + image.gamma
    assert np.all(np.abs(u[far]) == image.m)
    # The surround is exterior: the box lies inside the domain.
    assert image.surround == image.m


def test_mesh_tir_and_bir_against_the_exact_box():
    v, f = box_mesh()
    tir = cedar.make_from_mesh(v, f, res=4, kind="tir")
    t = tir.values()
    exact = box_distance(centres(tir))
    half_diagonal = tir.sigma * np.sqrt(3) / 2
    # ±1: the closed cell box misses the boundary on that side; so |d(centre)| ≥ 0 on the side.
    assert np.all(exact[t == -1] < 0) and np.all(exact[t == 1] > 0)
    # Cells whose box certainly misses the surface (by more than rounding) are decided.
    assert np.all(t[np.abs(exact) > half_diagonal * 1.01] != 0)
    bir = cedar.make_from_mesh(v, f, res=4, kind="bir")
    b = bir.values()
    e = box_distance(centres(bir))
    assert np.all(b[e < -1e-12] == 1) and np.all(b[e > 1e-12] == 0)


def test_read_mesh_gives_the_file(box_files):
    d, exts = box_files
    v, f = box_mesh()
    for ext in exts:
        rv, rf = cedar.read_mesh(str(d / f"box{ext}"))
        assert rv.dtype == np.float64 and rf.dtype == np.int64 and rv.shape[1] == 3
        # Every reader keeps the triangles (as coordinates; STL welds its vertices anew).
        np.testing.assert_array_equal(np.sort(rv[rf].reshape(-1, 9), axis=0),
                                      np.sort(v[f].reshape(-1, 9), axis=0), err_msg=ext)
    rv, rf = cedar.read_mesh(str(d / "box.obj"))
    np.testing.assert_array_equal(rv, v)
    np.testing.assert_array_equal(rf, f)


def test_two_dimensional_mesh_files(tmp_path):
    v = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    f = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    cedar.write_mesh(str(tmp_path / "sq.obj"), v, f)
    rv, rf = cedar.read_mesh(str(tmp_path / "sq.obj"), n=2)
    np.testing.assert_array_equal(rv, v)
    np.testing.assert_array_equal(rf, f)
    with pytest.raises(cedar.Error, match="n: mesh files hold 2-D or 3-D"):
        cedar.read_mesh(str(tmp_path / "sq.obj"), n=4)


@pytest.mark.skipif(not cedar.have_lib3mf, reason="cedar built without lib3mf")
def test_3mf_file_with_items_and_units(cli, examples, tmp_path):
    """A 3MF in inches with several build items: cedar.make reads it as `cedar make` does."""
    source = examples.parent / "tests" / "data" / "threemf" / "tetra_inch_items.3mf"
    v, f = cedar.read_mesh(str(source))
    assert len(f) > 0
    theirs, mine = tmp_path / "cli.cedar", tmp_path / "mine.cedar"
    cli("make", source, "-o", theirs, "--sigma", 2)
    cedar.make(str(source), sigma=2).write(str(mine))
    assert mine.read_bytes() == theirs.read_bytes()
    out = tmp_path / "back.3mf"
    cedar.write_mesh(str(out), v, f)
    v2, f2 = cedar.read_mesh(str(out))
    np.testing.assert_allclose(v2[f2], v[f], rtol=1e-6)  # 3MF stores float32


def cli_error(cli, *args):
    r = cli(*args, expect_ok=False)
    assert r.returncode == 1, r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("cedar: error: "), r.stderr
    return line[len("cedar: error: "):]


def test_open_mesh_needs_thicken(cli, tmp_path):
    v, f = box_mesh()
    path = tmp_path / "open.stl"
    cedar.write_mesh(str(path), v, f[1:])  # one triangle missing
    message = cli_error(cli, "make", path, "-o", tmp_path / "x.cedar", "--res", 4)
    with pytest.raises(cedar.Error) as e:
        cedar.make(str(path), res=4)
    assert str(e.value) == message
    assert "not closed" in message
    with pytest.raises(cedar.Error, match="not closed"):
        cedar.make_from_mesh(v, f[1:], res=4)
    # Thickened, the open surface is a solid: the same bytes as the CLI.
    theirs, mine = tmp_path / "cli.cedar", tmp_path / "mine.cedar"
    cli("make", path, "-o", theirs, "--res", 4, "--thicken", 0.25)
    image = cedar.make(str(path), res=4, thicken=0.25)
    image.write(str(mine))
    assert mine.read_bytes() == theirs.read_bytes()
    # The thickened solid is {x : d(x, S) ≤ T}; deep in the box's missing face's middle the
    # exact distance to the remaining triangles is large, so the cell centres there are outside.
    u = image.values()
    assert np.all(u[box_distance(centres(image)) > 0.25 + 2 * image.sigma] > 0)


def test_mesh_argument_errors(tmp_path, examples):
    v, f = box_mesh()
    bad = f.copy()
    bad[3, 2] = 8
    with pytest.raises(cedar.Error, match=r"faces\[3, 2\]: vertex index 8 is not in 0..7"):
        cedar.make_from_mesh(v, bad, res=4)
    with pytest.raises(cedar.Error, match=r"vertices: must have shape \(V, 3\)"):
        cedar.make_from_mesh(v[:, :2], f, res=4)
    with pytest.raises(cedar.Error, match="exactly one of res"):
        cedar.make_from_mesh(v, f)
    with pytest.raises(cedar.Error, match="domain"):
        cedar.make_from_mesh(v, f, res=4, domain=[0, 0, 0, 1])
    with pytest.raises(cedar.Error, match="mesh inputs only"):
        cedar.make(str(examples / "ball.json"), res=1, thicken=0.5)
    nan = v.copy()
    nan[0, 0] = np.nan
    with pytest.raises(cedar.Error, match="finite"):
        cedar.make_from_mesh(nan, f, res=4)
    with pytest.raises(cedar.Error):
        cedar.read_mesh(str(tmp_path / "missing.stl"))


@pytest.mark.parametrize("thicken", [None, 0.25])
def test_check_against_a_mesh_equals_cedar_check(box_files, cli, tmp_path, thicken):
    """cedar.check(image, MESH) is `cedar check --shape MESH --json` (correctness and tightness,
    by the library's independent mesh evaluation); a one-step over-claim in one cell is caught."""
    d, _ = box_files
    mesh = d / "box.stl"
    extra = [] if thicken is None else ["--thicken", thicken]
    options = {} if thicken is None else {"thicken": thicken}
    path = tmp_path / "box.cedar"
    cli("make", mesh, "-o", path, "--res", 4, "--delta", 0.75, *extra)
    expected = json.loads(cli("check", path, "--shape", mesh, "--json", *extra).stdout)
    image = cedar.read(str(path))
    got = cedar.check(image, str(mesh), **options)
    assert got == expected
    assert set(got) == {"file", "consistent", "maximal", "correct", "tight"}
    assert got["correct"]["violated"] == 0 and got["correct"]["checked"] > 0
    # Sabotage: the unsaturated claim nearest the surface grows by one step (an over-claim of γ
    # somewhere, as the exact box distance shows; the check must see a violation).
    u = image.values()
    exact = box_distance(centres(image))
    if thicken:  # the solid is every point within T of the surface: a hollow box
        exact = np.abs(exact) - thicken
    band = (u != 0) & (np.abs(u) < image.m)
    slack = np.where(band, np.abs(exact) - np.abs(image.distances()), np.inf)
    k = np.unravel_index(np.argmin(slack), u.shape)
    assert slack[k] < image.gamma  # one more step claims more than the exact distance
    u[k] += np.sign(u[k])
    bad = tmp_path / "bad.cedar"
    cedar.Image.from_values(u, like=image).write(str(bad))
    r = cli("check", bad, "--shape", mesh, "--json", *extra, expect_ok=False)
    assert r.returncode == 1
    got = cedar.check(cedar.read(str(bad)), str(mesh), **options)
    assert got == json.loads(r.stdout)
    assert got["correct"]["violated"] >= 1


def test_check_thicken_needs_a_mesh(examples):
    cdr = cedar.make(str(examples / "disk.json"), res=1)
    with pytest.raises(cedar.Error, match="thicken applies to a mesh shape only"):
        cedar.check(cdr, str(examples / "disk.json"), thicken=1.0)
    with pytest.raises(cedar.Error, match="a mesh is 3-D, the image 2-D"):
        cedar.check(cdr, "box.stl")
