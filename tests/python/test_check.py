"""cedar.check(image, shape) returns the report `cedar check --json` prints: the same keys and
the same values."""

import json

import pytest

import cedar


@pytest.mark.parametrize("scene,args", [
    ("bracket.json", ["--res", 1]),
    ("disk.json", ["--res", 2]),
])
@pytest.mark.parametrize("with_shape", [False, True])
def test_check_equals_cli_json(cli, examples, tmp_path, scene, args, with_shape):
    path = tmp_path / "k.cedar"
    cli("make", examples / scene, "-o", path, *args)
    extra = ["--shape", examples / scene] if with_shape else []
    expected = json.loads(cli("check", path, "--json", *extra).stdout)
    shape = str(examples / scene) if with_shape else None
    got = cedar.check(cedar.read(str(path)), shape)
    assert got == expected
    assert set(got) == ({"file", "consistent", "maximal", "correct", "tight"} if with_shape
                        else {"file", "consistent", "maximal"})
    # A scene object works as well as its path; an image made in memory has no file.
    made = cedar.make(cedar.load_scene(str(examples / scene)), res=args[1])
    got2 = cedar.check(made, cedar.load_scene(str(examples / scene)) if with_shape else None)
    assert got2["file"] is None
    assert {k: v for k, v in got2.items() if k != "file"} == {
        k: v for k, v in expected.items() if k != "file"}


def test_check_refuses_other_kinds_and_dimensions(examples):
    tir = cedar.make(str(examples / "disk.json"), res=1, kind="tir")
    with pytest.raises(cedar.Error, match="holds a tir"):
        cedar.check(tir)
    cdr = cedar.make(str(examples / "disk.json"), res=1)
    with pytest.raises(cedar.Error, match="the scene is 3-D, the image 2-D"):
        cedar.check(cdr, str(examples / "ball.json"))
