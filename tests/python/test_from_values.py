"""Image.from_values, both forms: round trips to the same image (the same file bytes), strided
and transposed arrays are read in their logical order (OpenVDB issue #1743), bad values are
refused with cedar's message."""

import numpy as np
import pytest

import cedar


@pytest.fixture(scope="module")
def bracket(examples):
    return cedar.make(str(examples / "bracket.json"), res=1)


def same_bytes(a, b, tmp_path):
    pa, pb = tmp_path / "a.cedar", tmp_path / "b.cedar"
    a.write(str(pa))
    b.write(str(pb))
    return pa.read_bytes() == pb.read_bytes()


def test_round_trip_like(bracket, tmp_path):
    v = bracket.values()
    back = cedar.Image.from_values(v, like=bracket)
    for attr in ("kind", "n", "shape", "sigma", "origin", "gamma", "m", "surround", "bits"):
        assert getattr(back, attr) == getattr(bracket, attr), attr
    np.testing.assert_array_equal(back.values(), v)
    assert same_bytes(back, bracket, tmp_path)


def test_round_trip_explicit(bracket, tmp_path):
    v = bracket.values()
    back = cedar.Image.from_values(v, kind="cdr", sigma=bracket.sigma, origin=bracket.origin,
                                   gamma=bracket.gamma, m=bracket.m, surround=bracket.surround,
                                   bits=bracket.bits)
    np.testing.assert_array_equal(back.values(), v)
    assert same_bytes(back, bracket, tmp_path)


def test_transposed_and_strided_arrays_keep_their_logical_order(bracket):
    v = bracket.values()
    # The same logical array with other memory layouts: Fortran order, a transposed copy seen
    # through a transpose, and every other element of a larger array.
    fortran = np.asfortranarray(v)
    transposed = np.ascontiguousarray(v.transpose()).transpose()
    big = np.zeros(tuple(2 * s for s in v.shape), dtype=np.int32)
    big[::2, ::2, ::2] = v
    strided = big[::2, ::2, ::2]
    for a in (fortran, transposed, strided):
        assert not a.flags.c_contiguous
        np.testing.assert_array_equal(a, v)
        back = cedar.Image.from_values(a, like=bracket)
        np.testing.assert_array_equal(back.values(), v)
    # An asymmetric image transposed on purpose is a different image, not the same one.
    t = cedar.Image.from_values(v.transpose(), like=bracket)
    assert t.shape == tuple(reversed(v.shape))
    np.testing.assert_array_equal(t.values(), v.transpose())


def test_other_integer_dtypes(examples):
    tir = cedar.make(str(examples / "disk.json"), res=1, kind="tir")
    v = tir.values()
    for dtype in (np.int8, np.int16, np.int64):
        back = cedar.Image.from_values(v.astype(dtype), like=tir)
        np.testing.assert_array_equal(back.values(), v)


def test_bad_values_raise_cedar_errors(bracket):
    v = bracket.values().copy()
    v[1, 2, 3] = bracket.m + 1
    with pytest.raises(cedar.Error, match=r"cell \(3, 2, 1\) holds %d, outside the cdr range"
                       % (bracket.m + 1)):
        cedar.Image.from_values(v, like=bracket)
    with pytest.raises(cedar.Error, match="integer array"):
        cedar.Image.from_values(bracket.values().astype(float), like=bracket)
    with pytest.raises(cedar.Error, match="surround"):
        cedar.Image.from_values(bracket.values(), like=bracket, surround=3)
    with pytest.raises(cedar.Error, match="outside every image's range"):
        cedar.Image.from_values(np.full((2, 2), 2**40, dtype=np.int64), kind="bir", sigma=1.0,
                                surround=0)
    with pytest.raises(cedar.Error, match="sigma"):
        cedar.Image.from_values(np.zeros((2, 2), np.int32), kind="bir", sigma=-1.0, surround=0)
    assert issubclass(cedar.Error, RuntimeError)
