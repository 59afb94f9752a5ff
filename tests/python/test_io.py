"""cedar.read and Image.write for every image format, byte for byte what `cedar convert`
writes, and read back to the same values."""

import os
import re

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


def test_moved_module_finds_its_moved_plugin(made, tmp_path):
    """The module registers <its directory>/../../lib/cedar for the OpenVDB plugin: a copy of the
    build tree's python/cedar and lib/cedar elsewhere (a moved build tree) loads the copied plugin,
    without CEDAR_PLUGIN_DIR. LD_DEBUG=files names the file loaded: the build tree's own plugin
    is also on the search list, so the .vdb round trip alone would pass without the rule."""
    if os.environ.get("CEDAR_HAVE_OPENVDB") != "TRUE":
        pytest.skip("cedar built without OpenVDB")
    import shutil
    import subprocess
    import sys
    module_dir = os.path.dirname(cedar.__file__)
    plugin = os.path.join(module_dir, "..", "..", "lib", "cedar", "libcedar_vdb.so")
    assert os.path.isfile(plugin), plugin
    moved = tmp_path / "moved"
    shutil.copytree(module_dir, moved / "python" / "cedar",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (moved / "lib" / "cedar").mkdir(parents=True)
    shutil.copy2(plugin, moved / "lib" / "cedar" / "libcedar_vdb.so")
    env = {k: v for k, v in os.environ.items() if k != "CEDAR_PLUGIN_DIR"}
    env.update(PYTHONPATH=str(moved / "python"), LD_DEBUG="files")
    script = ("import sys, numpy, cedar; i = cedar.read(sys.argv[1]); i.write(sys.argv[2]); "
              "b = cedar.read(sys.argv[2]); assert b.shape == i.shape and b.kind == 'cdr'; "
              "assert cedar.__file__.startswith(sys.argv[3]), cedar.__file__")
    run = subprocess.run([sys.executable, "-c", script, str(made / "bracket.cedar"),
                          str(tmp_path / "x.vdb"), str(moved)],
                         env=env, cwd=tmp_path, capture_output=True, text=True, check=False)
    own = [line for line in run.stderr.splitlines() if not re.match(r"\s*\d+:", line)]
    assert run.returncode == 0, "\n".join(own)
    loaded = [line for line in run.stderr.splitlines()
              if "libcedar_vdb.so" in line and "calling init" in line]
    assert loaded and all(str(moved / "lib" / "cedar") in line for line in loaded), loaded
