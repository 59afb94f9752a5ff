"""cedar.read and Image.write for every image format, byte for byte what `cedar convert`
writes, and read back to the same values."""

import os

import numpy as np
import pytest

import cedar

FORMATS = [  # (extension, write options, cedar convert flags)
    (".cedar", {}, []),
    (".nrrd", {}, []),
    (".nrrd", {"compress": True}, ["--gzip"]),
    (".nrrd", {"values": "distance"}, ["--as", "distance"]),
    (".mha", {}, []),
    (".mha", {"compress": True, "values": "distance"}, ["--gzip", "--as", "distance"]),
    (".mhd", {}, []),
    (".vdb", {}, []),
]


@pytest.fixture(scope="module")
def made(examples, tmp_path_factory, cli):
    """The bracket's CDR (3-D, δ = 3σ so that .vdb takes it without a warning), its disk TIR
    (2-D), both written by `cedar make`."""
    d = tmp_path_factory.mktemp("made")
    cli("make", examples / "bracket.json", "-o", d / "bracket.cedar", "--res", 1,
        "--delta-cells", 3)
    cli("make", examples / "disk.json", "-o", d / "disk.cedar", "--res", 2, "--kind", "tir")
    return d


@pytest.mark.parametrize("ext,options,flags", FORMATS)
def test_write_equals_cedar_convert(made, cli, tmp_path, ext, options, flags):
    source = made / "bracket.cedar"
    if ext == ".vdb" and os.environ.get("CEDAR_HAVE_OPENVDB") != "TRUE":
        pytest.skip("cedar built without OpenVDB")
    image = cedar.read(str(source))
    assert image.path == str(source)
    # The same file name in two directories: a .mhd header names its .raw file.
    (tmp_path / "mine").mkdir()
    (tmp_path / "cli").mkdir()
    mine, theirs = tmp_path / "mine" / f"k{ext}", tmp_path / "cli" / f"k{ext}"
    image.write(str(mine), **options)
    if ext == ".cedar":
        theirs = source  # cedar convert copies no .cedar to a .cedar; make wrote this one
    else:
        cli("convert", source, "-o", theirs, *flags)
    assert mine.read_bytes() == theirs.read_bytes()
    if ext == ".mhd":
        raw_mine, raw_cli = tmp_path / "mine" / "k.raw", tmp_path / "cli" / "k.raw"
        assert raw_mine.read_bytes() == raw_cli.read_bytes()
    back = cedar.read(str(mine))
    if options.get("values") == "distance":
        # A float volume becomes a CDR again by quantisation: its claims are lower bounds of the
        # exported distances, never more (docs/format.md "Interchange").
        assert back.kind == "cdr" and back.shape == image.shape
        assert np.all(np.abs(back.distances()) <= np.abs(image.distances()) + 1e-12)
    else:
        np.testing.assert_array_equal(back.values(), image.values())
        assert (back.kind, back.sigma, back.origin, back.gamma, back.m, back.surround) == (
            image.kind, image.sigma, image.origin, image.gamma, image.m, image.surround)


@pytest.mark.parametrize("ext", [".cedar", ".nrrd", ".mha", ".mhd"])
def test_two_dimensional_tir_round_trips(made, tmp_path, ext):
    image = cedar.read(str(made / "disk.cedar"))
    assert image.kind == "tir" and image.n == 2 and image.gamma is None and image.m is None
    path = tmp_path / f"disk{ext}"
    image.write(str(path))
    back = cedar.read(str(path))
    assert back.kind == "tir"
    np.testing.assert_array_equal(back.values(), image.values())


def test_write_errors_are_cedar_errors(made, tmp_path):
    image = cedar.read(str(made / "disk.cedar"))
    with pytest.raises(cedar.Error, match="vdb"):
        image.write(str(tmp_path / "x.vdb"))  # a 2-D TIR is no level set
    assert not (tmp_path / "x.vdb").exists()
    with pytest.raises(cedar.Error, match="distance"):
        image.write(str(tmp_path / "x.nrrd"), values="distance")  # only a CDR has distances
    with pytest.raises(cedar.Error, match="values"):
        image.write(str(tmp_path / "x.nrrd"), values="bogus")
    with pytest.raises(cedar.Error):
        image.write(str(tmp_path / "x.stl"))  # not an image format
    assert not (tmp_path / "x.stl").exists()
