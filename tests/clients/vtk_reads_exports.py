#!/usr/bin/python3
"""Real-client test (SPEC §9, docs/format.md "Interchange"): VTK's own readers load cedar's
NRRD and MetaImage exports, and the values, spacing and origin they report match the image as
`cedar dump FILE --json` prints it (origin = centre of cell 0 = o + sigma/2); each integer export
converted back to .cedar is byte-identical to the original.

usage: vtk_reads_exports.py CEDAR SOURCE_DIR WORK_DIR
Exit 77 (ctest SKIP_RETURN_CODE) only when the vtk python module is absent.
Every export is written raw and compressed (--gzip). CEDAR_CLIENT_SABOTAGE=1 flips a byte of the
samples of every export before VTK reads it (the last, or one in the middle of compressed data):
the test must then fail (this shows that the value comparison bites).
"""
import json
import os
import shutil
import subprocess
import sys

try:
    from vtkmodules.vtkIOImage import vtkMetaImageReader, vtkNrrdReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
except ImportError as e:  # the package (python3-vtk9) is not installed
    print(f"SKIP: the vtk python module is absent ({e}); install python3-vtk9")
    sys.exit(77)

cedar, source, work = sys.argv[1], sys.argv[2], sys.argv[3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
failures = []


def run(*args):
    r = subprocess.run([cedar, *args], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"cedar {' '.join(args)} failed ({r.returncode}): {r.stderr}")
    return r.stdout


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def close(a, b):
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


images = []
# The ball (3-D) and the disk (2-D) in every kind; sizes > 9 on axis 0 (VTK's NRRD reader takes a
# first axis of at most 9 samples for vector components).
# Every kind and b in {2, 8, 16} over the two scenes (kept small: VTK's start-up dominates).
for scene, res, kinds in (("ball.json", "1", (("cdr", "8"), ("bir", None))),
                          ("disk.json", "2", (("cdr", "16"), ("cdr", "2"), ("tir", None)))):
    for kind, bits in kinds:
        name = os.path.join(work, f"{scene.split('.')[0]}_{kind}{bits or ''}.cedar")
        args = ["make", os.path.join(source, "examples", scene), "--res", res, "--kind", kind, "-o", name]
        if bits:
            args += ["--bits", bits]
        run(*args)
        images.append(name)

readers = {".nrrd": vtkNrrdReader, ".mha": vtkMetaImageReader, ".mhd": vtkMetaImageReader}


def sabotage(out, ext, gz):
    """Flips a byte of the samples: the last (raw), or one in the middle of the compressed data."""
    data_file = out.replace(".mhd", ".zraw" if gz else ".raw")
    raw = bytearray(open(data_file, "rb").read())
    at = len(raw) - 1
    if gz:
        start = 0
        if ext != ".mhd":
            end = b"ElementDataFile = LOCAL\n" if ext == ".mha" else b"\n\n"
            start = raw.index(end) + len(end)
        at = start + (len(raw) - start) // 2
    raw[at] ^= 0x40
    open(data_file, "wb").write(bytes(raw))


for image in images:
    dump = json.loads(run("dump", image, "--json"))
    n, size, sigma = dump["n"], dump["size"], dump["sigma"]
    # Raw and compressed (--gzip: gzip NRRD, zlib MetaImage; a .mha streams its data after a
    # header whose CompressedDataSize is filled in last, in a fixed-width field).
    for ext, cls, gz in ((e, c, g) for e, c in readers.items() for g in (False, True)):
        for as_ in ("integers", "distance"):
            if as_ == "distance" and dump["kind"] != "cdr":
                continue
            out = image.replace(".cedar", f"_{as_}{'_gz' if gz else ''}{ext}")
            run("convert", image, "-o", out, "--as", as_, *(["--gzip"] if gz else []))
            if os.environ.get("CEDAR_CLIENT_SABOTAGE") == "1":
                sabotage(out, ext, gz)
            if as_ == "integers" and os.environ.get("CEDAR_CLIENT_SABOTAGE") != "1":
                # Back to .cedar: the same bytes (the acceptance criterion of the CLI).
                back = out + ".cedar"
                run("convert", out, "-o", back)
                check(open(back, "rb").read() == open(image, "rb").read(),
                      f"{back}: not byte-identical to {os.path.basename(image)}")
            reader = cls()
            reader.SetFileName(out)
            reader.Update()
            vol = reader.GetOutput()
            what = f"{os.path.basename(out)} via {cls.__name__}"
            dims = vol.GetDimensions()
            check(list(dims[:n]) == size and all(d == 1 for d in dims[n:]),
                  f"{what}: dimensions {dims}, cedar says {size}")
            spacing = vol.GetSpacing()
            check(all(close(spacing[i], sigma) for i in range(n)),
                  f"{what}: spacing {spacing}, cedar says {sigma}")
            origin = vol.GetOrigin()
            expect = [o + sigma / 2 for o in dump["origin"]]
            check(all(close(origin[i], expect[i]) for i in range(n)),
                  f"{what}: origin {origin}, cedar's cell-0 centre {expect}")
            scalars = vol.GetPointData().GetScalars()
            check(scalars is not None and scalars.GetNumberOfComponents() == 1,
                  f"{what}: not one scalar per point")
            if scalars is None:
                continue
            values = vtk_to_numpy(scalars).ravel().tolist()
            if as_ == "integers":
                expect_values = dump["values"]
                ok = values == expect_values
            else:
                gamma = dump["gamma"]
                import struct
                expect_values = [struct.unpack("f", struct.pack("f", gamma * u))[0] for u in dump["values"]]
                ok = values == expect_values
            bad = next((k for k, (a, b) in enumerate(zip(values, expect_values)) if a != b), None)
            check(ok and len(values) == len(expect_values),
                  f"{what}: values differ (count {len(values)} vs {len(expect_values)}, first at {bad})")

print(f"{len(images)} images, each exported as .nrrd, .mha, .mhd, raw and --gzip (and --as distance); "
      f"{len(failures)} failures")
sys.exit(1 if failures else 0)
