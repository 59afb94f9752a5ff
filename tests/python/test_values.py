"""Image attributes and values() equal `cedar dump` cell by cell; distances() and claims_at()
are certified lower bounds of the exact distance to the ball and the disk (analytic oracles)."""

import math

import numpy as np
import pytest

import cedar

CASES = [  # (scene, kind, make arguments): 2-D and 3-D, every kind
    ("disk.json", "cdr", dict(res=2)),
    ("disk.json", "tir", dict(res=2)),
    ("disk.json", "bir", dict(res=1)),
    ("ball.json", "cdr", dict(res=1, delta=3.0, bits=6)),
    ("ball.json", "tir", dict(sigma=0.75)),
    ("bracket.json", "cdr", dict(res=1)),
]


def make_both(cli, examples, tmp_path, scene, kind, kw):
    """The same image made by the module and by `cedar make`, which writes it to a file."""
    image = cedar.make(str(examples / scene), kind=kind, **kw)
    path = tmp_path / f"{kind}.cedar"
    args = ["make", examples / scene, "-o", path, "--kind", kind]
    for key, flag in (("res", "--res"), ("sigma", "--sigma"), ("delta", "--delta"),
                      ("bits", "--bits")):
        if key in kw:
            args += [flag, kw[key]]
    cli(*args)
    return image, path


@pytest.mark.parametrize("scene,kind,kw", CASES)
def test_values_equal_cedar_dump(cli, dump, examples, tmp_path, scene, kind, kw):
    image, path = make_both(cli, examples, tmp_path, scene, kind, kw)
    d = dump(path)
    assert image.kind == d["kind"] == kind
    assert image.n == d["n"]
    assert image.shape == tuple(reversed(d["size"]))
    assert image.sigma == d["sigma"]
    assert image.origin == tuple(d["origin"])
    assert image.surround == d["surround"]
    assert image.gamma == d["gamma"] and image.m == d["m"]
    values = image.values()
    assert values.dtype == np.int32 and values.flags.c_contiguous
    assert values.shape == image.shape
    # dump's values are flat with axis 0 fastest: C order of the reversed shape.
    expected = np.array(d["values"], dtype=np.int32).reshape(image.shape)
    np.testing.assert_array_equal(values, expected)
    # cell (i, j[, k]) is values()[..., j, i]: check one asymmetric cell explicitly.
    size = d["size"]
    p = [s // 3 for s in size]
    flat = sum(p[i] * math.prod(size[:i]) for i in range(len(size)))
    assert values[tuple(reversed(p))] == d["values"][flat]
    # The file the CLI wrote reads back as the same image.
    np.testing.assert_array_equal(cedar.read(str(path)).values(), values)


def ball_distance(points, centre, radius):
    return np.linalg.norm(points - np.asarray(centre, dtype=float), axis=-1) - radius


def centres(image):
    """World centres of every cell, array of shape image.shape + (n,), in (x, y, z) order."""
    axes = [image.origin[i] + image.sigma * (np.arange(s) + 0.5)
            for i, s in enumerate(reversed(image.shape))]
    grids = np.meshgrid(*reversed(axes), indexing="ij")  # numpy order (z, y, x)
    return np.stack(list(reversed(grids)), axis=-1)


@pytest.mark.parametrize("scene,centre,kw", [
    ("disk.json", (8, 8), dict(res=4)),
    ("ball.json", (8, 8, 8), dict(res=2, delta=2.0)),
])
def test_distances_are_certified_lower_bounds(examples, scene, centre, kw):
    image = cedar.make(str(examples / scene), **kw)
    u = image.values()
    d = image.distances()
    assert d.dtype == np.float64 and d.shape == u.shape
    # sign(u) * gamma (|u| - 1/2), 0 where u = 0 (rounded down in magnitude: at most an ulp less).
    formula = np.sign(u) * image.gamma * (np.abs(u) - 0.5)
    assert np.all(np.abs(d) <= np.abs(formula)) and np.all(np.sign(d) == np.sign(u))
    np.testing.assert_allclose(d, formula, rtol=1e-15, atol=0)
    exact = ball_distance(centres(image), centre, 5.0)
    claimed = u != 0
    assert claimed.sum() > 0.9 * u.size  # not vacuous: most cells claim something
    # Each claim holds for the exact distance: outside by at least d, inside by at least -d.
    assert np.all(np.sign(exact[claimed]) == np.sign(d[claimed]))
    assert np.all(np.abs(exact[claimed]) >= np.abs(d[claimed]) - 1e-12)  # numpy's rounding


@pytest.mark.parametrize("scene,centre,kw,seed", [
    ("disk.json", (8, 8), dict(res=2), 1),
    ("ball.json", (8, 8, 8), dict(res=1, delta=3.0), 2),
])
def test_claims_at_are_certified_and_not_vacuous(examples, scene, centre, kw, seed):
    image = cedar.make(str(examples / scene), **kw)
    rng = np.random.default_rng(seed)
    n = image.n
    # Points over the domain and beyond it (surround balls hold those).
    points = rng.uniform(-4.0, 20.0, size=(4000, n))
    claims = image.claims_at(points)
    assert claims.shape == (len(points),) and claims.dtype == np.float64
    exact = ball_distance(points, centre, 5.0)
    said = claims != 0
    assert np.all(np.sign(claims[said]) == np.sign(exact[said])), f"seed {seed}"
    assert np.all(np.abs(exact[said]) >= np.abs(claims[said]) - 1e-12), f"seed {seed}"
    # Beyond a cell diagonal and a quantum from the boundary the balls certify every point (the
    # nearest centre c is within σ√n/2 and claims rad ≥ d(c) − γ > ‖x − c‖).
    far = np.abs(exact) > image.sigma * math.sqrt(n) + image.gamma
    assert far.sum() > 1000 and np.all(said[far]), f"seed {seed}"
    # At a cell centre its own ball gives rad(u) at least: claims_at >= |distances()| there.
    c = centres(image).reshape(-1, n)
    d = image.distances().reshape(-1)
    at = image.claims_at(c)
    nz = d != 0
    assert np.all(np.sign(at[nz]) == np.sign(d[nz]))
    assert np.all(np.abs(at[nz]) >= np.abs(d[nz]))
    # The same for a transposed (non-contiguous) points array.
    pt = np.ascontiguousarray(points.T).T
    assert not pt.flags.c_contiguous
    np.testing.assert_array_equal(image.claims_at(pt), claims)


def test_claims_at_rejects_bad_points(examples):
    image = cedar.make(str(examples / "disk.json"), res=1)
    with pytest.raises(cedar.Error, match=r"shape \(N, 2\)"):
        image.claims_at(np.zeros((3, 3)))
    with pytest.raises(cedar.Error, match="must be finite"):
        image.claims_at(np.array([[1.0, math.nan]]))
    tir = cedar.make(str(examples / "disk.json"), res=1, kind="tir")
    with pytest.raises(cedar.Error, match="tir"):
        tir.claims_at(np.zeros((1, 2)))
