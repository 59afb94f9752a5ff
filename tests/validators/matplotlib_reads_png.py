#!/usr/bin/python3
"""Validator (issue 12): matplotlib's imread (Pillow's PNG decoder, what a Python user's script
calls) reads every PNG cedar writes — `cedar render` of every example's CDR, TIR and BIR (the
images of the fixture, at 4 cells per mm) (2-D images; 3-D slices across axis 2, and for CDRs
across each axis), with the scene's true boundary — as an 8-bit RGB or RGBA picture of the size
the PNG header declares, not of one colour; and for the CDRs the picture's colours say what
cedar's docs say (docs/cli.md `cedar render`: blue inside, red outside): the disk's picture at 8
pixels a cell has about 64 blue pixels per inside cell (the grid lines take the rest), the
ball's slice both colours. It must bite: a truncated PNG raises.

usage: matplotlib_reads_png.py CEDAR SOURCE_DIR WORK_DIR MESHES_DIR
Exit 77 when matplotlib is absent.
"""
import json
import os
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from validator_common import Run, skip  # noqa: E402

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image
    import numpy
except ImportError as e:
    skip(f"matplotlib is absent ({e}); install python3-matplotlib")


def header_size(png):
    head = open(png, "rb").read(24)
    return struct.unpack(">II", head[16:24]) if head[12:16] == b"IHDR" else None


run = Run("matplotlib_reads_png.py")
pictures = []  # (png, scene, kind)
images = {(m["image"], m["scene"], m["kind"], m["dimension"]) for m in run.meshes([".obj"])}
for image, scene, kind, dimension in sorted(images):
    stem = os.path.splitext(os.path.basename(image))[0]
    for axis in ("2",) if dimension == 2 or kind != "cdr" else ("0", "1", "2"):
        png = run.path(f"{stem}_{axis}.png")
        args = ["render", image, "-o", png, "--shape", scene]
        if dimension == 3:
            args += ["--axis", axis]
        run.cedar_run(*args)
        pictures.append((png, scene, kind))

for png, scene, kind in pictures:
    name = os.path.basename(png)
    try:
        picture = matplotlib.image.imread(png)
    except Exception as e:  # noqa: BLE001 -- any decoder error is the finding
        run.check(False, f"{name}: matplotlib cannot read it: {e}")
        continue
    width, height = header_size(png) or (None, None)
    run.check(picture.ndim == 3 and picture.shape[:2] == (height, width) and
              picture.shape[2] in (3, 4),
              f"{name}: matplotlib reads shape {picture.shape}, the header says {width} x {height}")
    run.check(picture.dtype == numpy.float32 and 0 <= picture.min() and picture.max() <= 1,
              f"{name}: {picture.dtype} values in [{picture.min()}, {picture.max()}]")
    run.check(float(picture.std(axis=(0, 1)).max()) > 0.05, f"{name}: (nearly) one colour")

# The colours mean what the docs say: the disk's and the ball's CDR, inside blue, outside red.
for stem, n in (("disk", 2), ("ball", 3)):
    image = os.path.join(run.meshes_dir, f"{stem}_cdr.cedar")
    dump = json.loads(run.cedar_run("dump", image, "--json"))
    size = dump["size"]
    png = run.path(f"{stem}_colours.png")
    args = ["render", image, "-o", png, "--cell-px", "8"]
    run.cedar_run(*(args if n == 2 else args + ["--axis", "2"]))
    picture = matplotlib.image.imread(png)[:, :, :3]
    blue = numpy.count_nonzero((picture[:, :, 2] > picture[:, :, 0] + 0.2))
    red = numpy.count_nonzero((picture[:, :, 0] > picture[:, :, 2] + 0.2))
    inside = sum(1 for u in dump["values"] if u < 0) if n == 2 else None
    run.check(blue > 0 and red > 0, f"{png}: {blue} blue and {red} red pixels")
    if inside is not None:
        # Each cell is 8 x 8 pixels; the inside cells are blue save their 1-pixel grid lines.
        run.check(abs(blue - 64 * inside) <= 0.3 * 64 * inside,
                  f"{png}: {blue} blue pixels for {inside} inside cells of 8 x 8 pixels")

# The validator bites: a truncated PNG.
truncated = run.path("truncated.png")
data = open(pictures[0][0], "rb").read()
open(truncated, "wb").write(data[: len(data) // 2])
try:
    matplotlib.image.imread(truncated)
    run.check(False, f"matplotlib reads the truncated {truncated}")
except Exception:  # noqa: BLE001
    run.check(True, "")

run.finish(f"matplotlib_reads_png: {len(pictures)} pictures and a truncated one")
