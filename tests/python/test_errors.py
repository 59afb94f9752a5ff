"""Errors raise cedar.Error (a RuntimeError) with the message the `cedar` program prints after
"cedar: error: " for the same input."""

import pytest

import cedar


def cli_error(cli, *args):
    r = cli(*args, expect_ok=False)
    assert r.returncode == 1, r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("cedar: error: "), r.stderr
    return line[len("cedar: error: "):]


def test_bad_scene_has_cedars_message(cli, tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"dimension": 2, "shape": {"ball": {"center": [0, 0], "radius": -1}}}')
    message = cli_error(cli, "scene", path)
    with pytest.raises(cedar.Error) as e:
        cedar.load_scene(str(path))
    assert str(e.value) == message
    assert "radius" in message
    with pytest.raises(RuntimeError):
        cedar.scene_from_json(path.read_text(), str(path))
    with pytest.raises(cedar.Error) as e:
        cedar.scene_from_json(path.read_text(), str(path))
    assert str(e.value) == message


def test_missing_and_corrupt_files(cli, tmp_path):
    missing = tmp_path / "missing.cedar"
    with pytest.raises(cedar.Error) as e:
        cedar.read(str(missing))
    assert str(e.value) == cli_error(cli, "info", missing)
    corrupt = tmp_path / "corrupt.nrrd"
    corrupt.write_bytes(b"NRRD0004\ntype: float\ndimension: 9\n\n")
    with pytest.raises(cedar.Error) as e:
        cedar.read(str(corrupt))
    assert str(e.value) == cli_error(cli, "info", corrupt)


def test_make_arguments(examples):
    scene = cedar.load_scene(str(examples / "disk.json"))
    assert scene.n == 2 and scene.domain == ((0.0, 0.0), (16.0, 16.0))
    with pytest.raises(cedar.Error, match="exactly one of res"):
        cedar.make(scene, res=1, sigma=1)
    with pytest.raises(cedar.Error, match="exactly one of res"):
        cedar.make(scene)
    with pytest.raises(cedar.Error, match="kind"):
        cedar.make(scene, res=1, kind="xyz")
    with pytest.raises(cedar.Error, match='apply to kind="cdr" only'):
        cedar.make(scene, res=1, kind="tir", bits=4)
    with pytest.raises(TypeError):
        cedar.make(42, res=1)
