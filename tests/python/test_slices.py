"""Slices (issue 16): cedar.slice_layers gives the layers `cedar slice` writes — the numbers of its
--json and the polylines of its .cli file, exactly —, cedar.slice the 2-D CDR of one section; and
both are checked against the exact section of a ball (a disk of radius √(r² − t²)): every claim of
the 2-D CDR is a lower bound of the exact in-plane distance, and every contour point lies within
its edge's certified bound of the exact circle."""

import json

import numpy as np
import pytest

import cedar

CENTRE, RADIUS = np.array([8.0, 8.0, 8.0]), 5.0  # examples/ball.json


def read_cli_layers(path):
    """[(z, [(dir, points (k, 2))…])…] from a Common Layer Interface ASCII file."""
    layers = []
    for line in path.read_text().splitlines():
        if line.startswith("$$LAYER/"):
            layers.append((float(line[len("$$LAYER/"):]), []))
        elif line.startswith("$$POLYLINE/"):
            numbers = line[len("$$POLYLINE/"):].split(",")
            ident, direction, count = int(numbers[0]), int(numbers[1]), int(numbers[2])
            xy = np.array([float(x) for x in numbers[3:]]).reshape(-1, 2)
            assert ident == 1 and len(xy) == count
            layers[-1][1].append((direction, xy))
    return layers


@pytest.fixture(scope="module")
def made(examples, tmp_path_factory, cli):
    d = tmp_path_factory.mktemp("slices")
    cli("make", examples / "ball.json", "-o", d / "ball.cedar", "--res", 2, "--delta-cells", 3)
    cli("make", examples / "bracket.json", "-o", d / "bracket.cedar", "--res", 2)
    return d


@pytest.mark.parametrize("name,options,flags", [
    ("ball", {"layer": 2.0}, []),
    ("ball", {"layer": 1.5, "axis": "x", "start": 1.25}, ["--axis", "x", "--start", 1.25]),
    ("ball", {"layer": 3.0, "axis": 1, "sigma": 0.75}, ["--axis", "1", "--sigma", 0.75]),
    ("bracket", {"layer": 1.0}, []),
    ("bracket", {"layer": 2.5, "axis": "y"}, ["--axis", "y"]),
])
def test_slice_layers_equal_cedar_slice(made, cli, tmp_path, name, options, flags):
    source = made / f"{name}.cedar"
    image = cedar.read(str(source))
    layers = cedar.slice_layers(image, threads=3, **options)
    out = tmp_path / "layers.cli"
    report = json.loads(cli("slice", source, "--layer", options["layer"], *flags, "-o", out,
                            "--json").stdout)
    assert len(layers) == len(report["layers"]) > 0
    for mine, theirs in zip(layers, report["layers"]):
        for key in ("z", "outer", "holes", "area", "perimeter", "bound"):
            assert mine[key] == theirs[key], key
        assert mine["outer"] + mine["holes"] == len(mine["contours"])
        assert "section" not in mine
    assert max(layer["bound"] for layer in layers) == report["bound"]
    polylines = read_cli_layers(out)
    assert len(polylines) == len(layers)
    for layer, (z, lines) in zip(layers, polylines):
        assert z == layer["z"]
        assert len(lines) == len(layer["contours"])
        for contour, (direction, xy) in zip(layer["contours"], lines):
            points = contour["points"]
            assert points.dtype == np.float64 and points.shape[1] == 2
            assert direction == (0 if contour["hole"] else 1)
            np.testing.assert_array_equal(xy, np.vstack([points, points[:1]]))
            assert len(contour["edge_bound"]) == len(points)
            assert contour["bound"] == contour["edge_bound"].max()
            # Orientation and nesting as documented: holes clockwise (negative area), and a
            # contour's depth is one more than its parent's.
            assert (contour["area"] < 0) == contour["hole"]
            parent = contour["parent"]
            assert contour["depth"] == (0 if parent < 0 else
                                        layer["contours"][parent]["depth"] + 1)
    if name == "bracket":
        assert any(layer["holes"] > 0 for layer in layers), "the bracket's bolt holes"


def plane(axis):
    return [a for a in range(3) if a != axis]


def disk_distance(points, axis, h):
    """The exact in-plane signed distance to the section of the ball by x_axis = h."""
    t = h - CENTRE[axis]
    rho = np.sqrt(RADIUS ** 2 - t ** 2)
    return np.linalg.norm(points - CENTRE[plane(axis)], axis=-1) - rho


def centres(image):
    idx = np.meshgrid(*[np.arange(s) for s in image.shape], indexing="ij")[::-1]
    return np.array(image.origin) + image.sigma * (np.stack(idx, axis=-1) + 0.5)


@pytest.mark.parametrize("axis,h", [(2, 8.0), (2, 11.3), (0, 5.6), (1, 9.9)])
def test_slice_of_the_ball_is_its_disk(made, axis, h):
    image = cedar.read(str(made / "ball.cedar"))
    section = cedar.slice(image, axis, h)
    assert section.kind == "cdr" and section.n == 2
    assert (section.gamma, section.m, section.sigma) == (image.gamma, image.m, image.sigma)
    assert section.origin == tuple(np.array(image.origin)[plane(axis)])
    u = section.values()
    exact = disk_distance(centres(section), axis, h)
    claims = u != 0
    assert (u < 0).any() and (u > 0).any()
    assert np.all(np.sign(u[claims]) == np.sign(exact[claims])), "a claim of the wrong side"
    over = np.abs(section.distances()[claims]) - np.abs(exact[claims])
    assert over.max() <= 1e-9, f"over-claim by {over.max()}"
    report = cedar.check(section)
    assert report["consistent"]["violated"] == 0 and report["consistent"]["checked"] > 0
    # The same image by every cell's rule (no pruning), for any thread count, and on a named
    # axis.
    ref = section.values()
    np.testing.assert_array_equal(cedar.slice(image, axis, h, prune=False).values(), ref)
    np.testing.assert_array_equal(cedar.slice(image, "xyz"[axis], h, threads=3).values(), ref)
    # Each contour point lies within its edge's certified bound of the exact circle.
    for contour in cedar.contours(section):
        p = contour["points"]
        q = np.roll(p, -1, axis=0)
        for s in (0.0, 0.5, 1.0):
            gap = np.abs(disk_distance(p + s * (q - p), axis, h))
            assert np.all(gap <= contour["edge_bound"] + 1e-9)


def test_layer_sections_and_contours(made):
    image = cedar.read(str(made / "ball.cedar"))
    layers = cedar.slice_layers(image, layer=4.0, sections=True)
    for layer in layers:
        section = layer["section"]
        np.testing.assert_array_equal(section.values(), cedar.slice(image, 2, layer["z"]).values())
        contours = cedar.contours(section)
        assert len(contours) == len(layer["contours"])
        for a, b in zip(contours, layer["contours"]):
            np.testing.assert_array_equal(a["points"], b["points"])
            np.testing.assert_array_equal(a["edge_bound"], b["edge_bound"])
    # In-plane sigma: the section's cells are that size, over the same cross-section.
    fine = cedar.slice(image, 2, 8.0, sigma=0.25)
    assert fine.sigma == 0.25 and fine.origin == image.origin[:2]
    assert fine.shape == tuple(int(np.ceil(s * image.sigma / 0.25)) for s in image.shape[1:])


def test_slice_errors(made, examples, cli):
    image = cedar.read(str(made / "ball.cedar"))
    disk = cedar.make(str(examples / "disk.json"), res=1)
    with pytest.raises(cedar.Error, match="cedar slice cuts 3-D CDRs"):
        cedar.slice(disk, 2, 1.0)
    tir = cedar.make(str(examples / "ball.json"), res=1, kind="tir")
    with pytest.raises(cedar.Error, match="cedar slice cuts 3-D CDRs"):
        cedar.slice_layers(tir, layer=1.0)
    # Read from a file, named as the CLI names it: the same message.
    path = made / "tir.cedar"
    tir.write(str(path))
    r = cli("slice", path, "--layer", 1, "-o", made / "never.cli", expect_ok=False)
    assert r.returncode == 1 and not (made / "never.cli").exists()
    with pytest.raises(cedar.Error) as e:
        cedar.slice_layers(cedar.read(str(path)), layer=1.0)
    assert r.stderr.strip().splitlines()[-1] == "cedar: error: " + str(e.value)
    with pytest.raises(cedar.Error, match="axis: expected x, y, z, 0, 1 or 2"):
        cedar.slice(image, "w", 1.0)
    with pytest.raises(cedar.Error, match="axis: expected x, y, z, 0, 1 or 2"):
        cedar.slice_layers(image, layer=1.0, axis=3)
    with pytest.raises(cedar.Error):
        cedar.slice_layers(image, layer=0.0)
    with pytest.raises(cedar.Error):
        cedar.slice_layers(image, layer=100.0)  # more than the domain's extent
    with pytest.raises(cedar.Error):
        cedar.slice(image, 2, float("nan"))
    with pytest.raises(cedar.Error, match="sigma"):
        cedar.slice(image, 2, 8.0, sigma=-1)
    with pytest.raises(cedar.Error, match="contours are of 2-D CDRs"):
        cedar.contours(image)


@pytest.mark.parametrize("options,flags", [
    ({}, []),
    ({"pixel": 0.3, "uncertain": True}, ["--pixel", 0.3, "--uncertain"]),
])
def test_layer_masks_equal_cedar_slice_pngs(made, cli, tmp_path, options, flags):
    Image = pytest.importorskip("PIL.Image")
    source = made / "bracket.cedar"
    layers = cedar.slice_layers(cedar.read(str(source)), layer=2.0, masks=True, **options)
    out = tmp_path / "masks"
    cli("slice", source, "--layer", 2.0, *flags, "-o", f"{out}/")
    files = sorted(out.glob("layer_*.png"))
    assert len(files) == len(layers) > 0
    for layer, path in zip(layers, files):
        mask = layer["mask"]
        assert mask.dtype == np.uint8 and mask.ndim == 3
        png = np.array(Image.open(path))
        if png.ndim == 2:
            png = png[:, :, None]
        np.testing.assert_array_equal(mask, png[:, :, :mask.shape[2]], err_msg=path.name)
        if options.get("uncertain"):
            assert set(np.unique(mask)) <= {0, 128, 255}
    with pytest.raises(cedar.Error, match="masks=True only"):
        cedar.slice_layers(cedar.read(str(source)), layer=2.0, pixel=0.3)
