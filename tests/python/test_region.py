"""cedar.read_region and the .cedar format version (issue 17): a region equals the slice of the
whole image's values (numpy, with the surround beyond the domain), reads a small part of a
version-2 file, and Image.write(format_version=...) writes what `cedar make --format-version`
writes."""

import random

import numpy as np
import pytest

import cedar


@pytest.fixture(scope="module")
def ball(examples, tmp_path_factory, cli):
    d = tmp_path_factory.mktemp("region")
    path = d / "ball.cedar"
    cli("make", examples / "ball.json", "-o", path, "--res", 12)  # 192^3: 3^3 chunks
    return path


def expected_crop(whole, lo, hi):
    """The oracle: numpy slicing of the whole image's values, the surround outside (axes
    reversed: values()[k, j, i] is cell (i, j, k))."""
    v = whole.values()
    n = v.ndim
    out = np.full([hi[n - 1 - a] - lo[n - 1 - a] for a in range(n)], whole.surround,
                  dtype=v.dtype)
    src, dst = [], []
    for a in range(n):  # array axis a is cell axis n - 1 - a
        i = n - 1 - a
        s0, s1 = max(lo[i], 0), min(hi[i], v.shape[a])
        if s0 >= s1:
            return out
        src.append(slice(s0, s1))
        dst.append(slice(s0 - lo[i], s1 - lo[i]))
    out[tuple(dst)] = v[tuple(src)]
    return out


def test_region_equals_the_crop(ball):
    whole = cedar.read(str(ball))
    size = list(reversed(whole.shape))  # cells per axis, (x, y, z)
    rng = random.Random(17)
    boxes = [([0, 0, 0], list(size)), ([5, 6, 7], [6, 7, 8]), ([-10, -5, 200], [3, 4, 230])]
    for _ in range(8):
        lo = [rng.randrange(-20, s + 10) for s in size]
        hi = [a + rng.randrange(1, 90) for a in lo]
        boxes.append((lo, hi))
    for lo, hi in boxes:
        region, cost = cedar.read_region(str(ball), lo, hi)
        assert region.kind == whole.kind
        assert list(reversed(region.shape)) == [h - l for l, h in zip(lo, hi)]
        np.testing.assert_array_equal(region.values(), expected_crop(whole, lo, hi),
                                      err_msg=f"box {lo} .. {hi}")
        # At most the file, plus the entry before each run of chunks (read with the run).
        assert cost["bytes_read"] <= cost["file_bytes"] + 32 * cost["chunks_read"]


def test_a_small_region_reads_a_small_part(ball):
    _, cost = cedar.read_region(str(ball), [70, 70, 70], [80, 80, 80])
    assert cost["chunks_read"] == 1
    assert cost["bytes_read"] * 4 < cost["file_bytes"], cost


def test_empty_box_is_an_error(ball):
    with pytest.raises(cedar.Error, match="region: empty on axis 1"):
        cedar.read_region(str(ball), [0, 5, 0], [1, 5, 1])


@pytest.mark.parametrize("version", [1, 2])
def test_format_version_writes_the_cli_bytes(examples, tmp_path, cli, version):
    cli("make", examples / "disk.json", "-o", tmp_path / "cli.cedar", "--res", 8,
        "--format-version", version)
    image = cedar.read(str(tmp_path / "cli.cedar"))
    image.write(str(tmp_path / "py.cedar"), format_version=version, threads=1)
    assert (tmp_path / "py.cedar").read_bytes() == (tmp_path / "cli.cedar").read_bytes()
    assert (tmp_path / "py.cedar").read_bytes()[10] == version
    if version == 2:
        image.write(str(tmp_path / "default.cedar"))
        assert (tmp_path / "default.cedar").read_bytes() == (tmp_path / "cli.cedar").read_bytes()


def test_format_version_is_for_cedar_files(examples, tmp_path):
    image = cedar.make(cedar.load_scene(str(examples / "disk.json")), res=4)
    with pytest.raises(cedar.Error, match="format version is for .cedar files only"):
        image.write(str(tmp_path / "d.nrrd"), format_version=1)
