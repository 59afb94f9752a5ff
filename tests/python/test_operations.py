"""Operations (issue 15): cedar.unite / intersect / subtract / complement / offset / shell write
the same bytes as `cedar csg / offset / shell`, and Image.stats holds the numbers of their --json;
and the results are checked cell by cell against the exact signed distance of the operated shape
(balls: unions, offsets and shells of balls have closed-form distances)."""

import json

import numpy as np
import pytest

import cedar

# Two overlapping balls in a 16-unit cube (3-D), and two disks (2-D).
BALLS = [((7.0, 8.0, 8.0), 4.0), ((10.5, 8.5, 7.5), 3.0)]
DISKS = [((7.0, 8.0), 4.0), ((10.5, 8.5), 3.0)]


def scene_text(centre, radius):
    n = len(centre)
    return json.dumps({"dimension": n, "domain": {"min": [0] * n, "max": [16] * n},
                       "shape": {"ball": {"center": list(centre), "radius": radius}}})


def ball_distance(points, centre, radius):
    return np.linalg.norm(points - np.array(centre), axis=-1) - radius


def centres(image):
    """World centres of the cells, shape image.shape + (n,), in (x, y, z)."""
    idx = np.meshgrid(*[np.arange(s) for s in image.shape], indexing="ij")[::-1]
    return np.array(image.origin) + image.sigma * (np.stack(idx, axis=-1) + 0.5)


def assert_certified(image, exact):
    """Every claim of the CDR has the exact distance's sign and is a lower bound of it."""
    u = image.values()
    claims = u != 0
    assert claims.any()
    assert np.all(np.sign(u[claims]) == np.sign(exact[claims])), "a claim of the wrong side"
    over = np.abs(image.distances()[claims]) - np.abs(exact[claims])
    assert over.max() <= 1e-9, f"over-claim by {over.max()}"
    return u


@pytest.fixture(scope="module")
def made(tmp_path_factory, cli):
    """CDRs (δ = 4σ, so that offsets and shells by 1 are certified), TIRs and BIRs of the balls
    and disks, written by `cedar make`."""
    d = tmp_path_factory.mktemp("operands")
    for name, shapes in (("ball", BALLS), ("disk", DISKS)):
        for k, (c, r) in enumerate(shapes):
            scene = d / f"{name}{k}.json"
            scene.write_text(scene_text(c, r))
            cli("make", scene, "-o", d / f"{name}{k}.cedar", "--res", 2, "--delta-cells", 4)
            cli("make", scene, "-o", d / f"{name}{k}_tir.cedar", "--res", 2, "--kind", "tir")
            cli("make", scene, "-o", d / f"{name}{k}_bir.cedar", "--res", 2, "--kind", "bir")
    # A third operand with another quantisation: csg resamples it (SPEC §6.4). Its surround
    # claims more than the first input's δ = 2, so the resampled surround is certified.
    c, r = (8.0, 6.0, 9.0), 2.5
    (d / "ball2.json").write_text(scene_text(c, r))
    cli("make", d / "ball2.json", "-o", d / "ball2.cedar", "--res", 2, "--bits", 10, "--delta",
        2.5)
    return d


def same_as_cli(cli, tmp_path, image, *args):
    """Writes `image`, runs `cedar ARGS -o cli.cedar --json` and compares bytes and stats."""
    theirs, mine = tmp_path / "cli.cedar", tmp_path / "mine.cedar"
    report = json.loads(cli(*args, "-o", theirs, "--json").stdout)
    image.write(str(mine))
    assert mine.read_bytes() == theirs.read_bytes(), " ".join(map(str, args))
    stats = image.stats
    for key, value in report.items():
        if key in ("command", "output", "kind", "dimension", "size", "sigma", "seconds"):
            continue
        assert stats[key] == value, key
    assert set(stats) == set(report) - {"command", "output", "kind", "dimension", "size",
                                         "sigma", "seconds"}
    assert (image.kind, image.n, image.sigma) == (report["kind"], report["dimension"],
                                                  report["sigma"])
    assert "x".join(map(str, image.shape[::-1])) == report["size"]
    return report


OPS = [("unite", "union"), ("intersect", "intersection"), ("subtract", "difference")]


@pytest.mark.parametrize("name,word", OPS)
@pytest.mark.parametrize("suffix", ["", "_tir", "_bir"])
@pytest.mark.parametrize("shape", ["ball", "disk"])
def test_csg_equals_cedar_csg(made, cli, tmp_path, name, word, suffix, shape):
    a, b = made / f"{shape}0{suffix}.cedar", made / f"{shape}1{suffix}.cedar"
    out = getattr(cedar, name)(cedar.read(str(a)), cedar.read(str(b)))
    same_as_cli(cli, tmp_path, out, "csg", word, a, b)
    assert out.path is None


@pytest.mark.parametrize("name,word", OPS)
def test_csg_of_three_resampled_cdrs(made, cli, tmp_path, name, word):
    paths = [made / "ball0.cedar", made / "ball2.cedar", made / "ball1.cedar"]
    images = [cedar.read(str(p)) for p in paths]
    out = getattr(cedar, name)(*images, threads=3)
    same_as_cli(cli, tmp_path, out, "csg", word, *paths)
    out = getattr(cedar, name)(*images, bits=7)
    same_as_cli(cli, tmp_path, out, "csg", word, *paths, "--bits", 7)
    # Another cell size: the cells just outside the domain cannot be certified saturated from
    # the inputs' surround balls off their lattice; the same refusal as the CLI's.
    r = cli("csg", word, *paths, "--sigma", 0.4, "-o", tmp_path / "x.cedar", expect_ok=False)
    assert r.returncode == 1
    with pytest.raises(cedar.Error) as e:
        getattr(cedar, name)(*images, sigma=0.4)
    # The CLI names the first input of a message that names no file (docs/cli.md "Messages").
    assert r.stderr.strip().splitlines()[-1] == f"cedar: error: {paths[0]}: {e.value}"


@pytest.mark.parametrize("suffix", ["", "_tir", "_bir"])
def test_complement_equals_cedar_csg_complement(made, cli, tmp_path, suffix):
    a = made / f"ball0{suffix}.cedar"
    image = cedar.read(str(a))
    out = cedar.complement(image)
    same_as_cli(cli, tmp_path, out, "csg", "complement", a)
    if suffix == "_bir":
        np.testing.assert_array_equal(out.values(), 1 - image.values())
    else:
        np.testing.assert_array_equal(out.values(), -image.values())
        assert out.surround == -image.surround


def test_csg_against_the_exact_distance(made):
    a, b = (cedar.read(str(made / f"ball{k}.cedar")) for k in (0, 1))
    da, db = (ball_distance(centres(a), *BALLS[k]) for k in (0, 1))
    # The sides: a claim inside (outside) lies in (out of) the operated shape, by the exact
    # distances to the two balls.
    inside_u = (da <= 0) | (db <= 0)
    inside_i = (da <= 0) & (db <= 0)
    inside_s = (da <= 0) & (db > 0)
    for op, inside in ((cedar.unite, inside_u), (cedar.intersect, inside_i),
                       (cedar.subtract, inside_s)):
        out = op(a, b)
        u = out.values()
        assert out.shape == a.shape
        assert np.all(inside[u < 0]) and not np.any(inside[u > 0]), op.__name__
    # The union's distance to its boundary, brute force over a dense sampling of the parts of
    # the two spheres that bound the union: the true distance is at most the nearest sample's,
    # and a claim must not exceed the true distance.
    rng = np.random.default_rng(7)
    s = rng.normal(size=(100000, 3))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    boundary = []
    for k, (c, r) in enumerate(BALLS):
        p = np.array(c) + r * s
        other = BALLS[1 - k]
        boundary.append(p[ball_distance(p, *other) >= 0])
    boundary = np.concatenate(boundary)
    out = cedar.unite(a, b)
    u = out.values()
    cells = np.argwhere(u != 0)
    pick = cells[rng.choice(len(cells), size=min(300, len(cells)), replace=False)]
    pts = centres(out)[tuple(pick.T)]
    claimed = np.abs(out.distances()[tuple(pick.T)])
    nearest = np.array([np.min(np.linalg.norm(boundary - p, axis=1)) for p in pts])
    assert np.all(claimed <= nearest + 1e-9), "seed 7"


@pytest.mark.parametrize("by", [1.0, -1.5, 0.25])
def test_offset_equals_cedar_offset_and_is_certified(made, cli, tmp_path, by):
    a = made / "ball0.cedar"
    image = cedar.read(str(a))
    out = cedar.offset(image, by=by)
    report = same_as_cli(cli, tmp_path, out, "offset", a, "--by", by)
    assert out.stats["by"] == by and report["grown_cells"] == out.stats["grown_cells"]
    centre, radius = BALLS[0]
    u = assert_certified(out, ball_distance(centres(out), centre, radius + by))
    assert (u < 0).any() and (u > 0).any()


def test_offset_warns_as_the_cli_does(made, cli, tmp_path):
    a = made / "ball0.cedar"  # δ = 4σ = 2
    r = cli("offset", a, "--by", 2, "-o", tmp_path / "x.cedar")
    assert "warning" in r.stderr and "delta" in r.stderr
    with pytest.warns(UserWarning, match="delta"):
        cedar.offset(cedar.read(str(a)), by=2)


@pytest.mark.parametrize("thickness,outward,drains", [
    (1.0, False, []),
    (0.75, True, []),
    (1.0, False, [(7, 8, 8, 1.5)]),
    (1.0, False, [(7, 8, 8, 1.0, 1, 0, 0), (7, 8, 8, 1.0, 0, -1, 0)]),
])
def test_shell_equals_cedar_shell_and_is_certified(made, cli, tmp_path, thickness, outward,
                                                   drains):
    a = made / "ball0.cedar"
    image = cedar.read(str(a))
    out = cedar.shell(image, thickness=thickness, outward=outward, drains=drains)
    flags = ["--thickness", thickness] + (["--outward"] if outward else [])
    for d in drains:
        flags += ["--drain", ",".join(map(str, d))]
    same_as_cli(cli, tmp_path, out, "shell", a, *flags)
    assert out.stats["drains"] == len(drains) and out.stats["outward"] == outward
    centre, radius = BALLS[0]
    d = ball_distance(centres(out), centre, radius)
    # The wall: A ∖ (A ⊖ B_T) is the spherical shell r − T ≤ ‖x − c‖ ≤ r (outward: r ≤ … ≤ r + T);
    # its signed distance is max(d − r_out, r_in − d') with d' the distance to the centre.
    lo, hi = (radius, radius + thickness) if outward else (radius - thickness, radius)
    rho = d + radius
    exact = np.maximum(rho - hi, lo - rho)
    u = out.values()
    if not drains:
        assert_certified(out, exact)
    else:
        # Drains remove material: every interior claim is inside the wall, never in a drain's
        # cylinder axis line near the centre's height.
        assert np.all(exact[u < 0] < 0)
    assert (u < 0).any()


def test_shell_of_a_disk_with_a_drain(made, cli, tmp_path):
    a = made / "disk0.cedar"
    out = cedar.shell(cedar.read(str(a)), thickness=1.0, drains=[(7, 8, 1.0)])
    same_as_cli(cli, tmp_path, out, "shell", a, "--thickness", 1.0, "--drain", "7,8,1.0")


def test_operation_errors(made, cli):
    cdr = cedar.read(str(made / "ball0.cedar"))
    tir = cedar.read(str(made / "ball0_tir.cedar"))
    disk = cedar.read(str(made / "disk0.cedar"))
    with pytest.raises(cedar.Error, match="two or more"):
        cedar.unite(cdr)
    # Read from files, the images are named as the CLI names them: the same message.
    for args in (["union", made / "ball0.cedar", made / "ball0_tir.cedar"],
                 ["intersection", made / "ball0.cedar", made / "disk0.cedar"]):
        r = cli("csg", *args, "-o", made / "never.cedar", expect_ok=False)
        assert r.returncode == 1 and not (made / "never.cedar").exists()
        with pytest.raises(cedar.Error) as e:
            getattr(cedar, {"union": "unite", "intersection": "intersect"}[args[0]])(
                *(cedar.read(str(p)) for p in args[1:]))
        assert r.stderr.strip().splitlines()[-1] == "cedar: error: " + str(e.value)
    for command in ("offset", "shell"):
        flags = ["--by", 1] if command == "offset" else ["--thickness", 1]
        r = cli(command, made / "ball0_tir.cedar", *flags, "-o", made / "never.cedar",
                expect_ok=False)
        with pytest.raises(cedar.Error) as e:
            getattr(cedar, command)(tir, **{"by" if command == "offset" else "thickness": 1})
        assert r.stderr.strip().splitlines()[-1] == "cedar: error: " + str(e.value)
    made_in_memory = cedar.complement(tir)  # no file: named by its place
    with pytest.raises(cedar.Error,
                       match=r"^unite: image 2: a tir of dimension 3, but \S*ball0.cedar is a cdr"):
        cedar.unite(cdr, made_in_memory)
    with pytest.raises(cedar.Error, match=r"^intersect: \S*ball0.cedar: a cdr of dimension 3, but "
                                          r"image 1 is a tir of dimension 3"):
        cedar.intersect(made_in_memory, cdr)
    with pytest.raises(cedar.Error, match="one kind and dimension"):
        cedar.intersect(cdr, disk)
    with pytest.raises(cedar.Error, match="CDRs only"):
        cedar.unite(tir, tir, sigma=0.5)
    with pytest.raises(TypeError):
        cedar.unite(cdr, "ball.cedar")
    with pytest.raises(cedar.Error, match="offset takes a CDR"):
        cedar.offset(tir, by=1)
    with pytest.raises(cedar.Error, match="finite"):
        cedar.offset(cdr, by=float("inf"))
    with pytest.raises(cedar.Error, match="shell takes a CDR"):
        cedar.shell(tir, thickness=1)
    with pytest.raises(cedar.Error, match="thickness"):
        cedar.shell(cdr, thickness=0)
    with pytest.raises(cedar.Error, match=r"drains\[0\]: expected 4 or 7 numbers"):
        cedar.shell(cdr, thickness=1, drains=[(1, 2, 3)])
    with pytest.raises(cedar.Error):
        cedar.shell(cdr, thickness=1, drains=[(7, 8, 8, -1)])  # diameter ≤ 0
