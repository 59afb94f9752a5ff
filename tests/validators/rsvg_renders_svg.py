#!/usr/bin/python3
"""Validator (issue 12): librsvg's rsvg-convert (librsvg2-bin), the SVG renderer of GNOME and of
many documentation pipelines, renders every SVG cedar writes — the contours of every 2-D
example's CDR, TIR and BIR at 4 cells per mm, with and without --grid — without an error or a
warning, into a PNG of the SVG's declared width and height. It must bite: a truncated SVG fails.

usage: rsvg_renders_svg.py CEDAR SOURCE_DIR WORK_DIR MESHES_DIR
Exit 77 when rsvg-convert is absent.
"""
import os
import re
import shutil
import struct
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from validator_common import Run, skip  # noqa: E402

if shutil.which("rsvg-convert") is None:
    skip("rsvg-convert is absent; install the Debian package librsvg2-bin")


def render(svg):
    """(exit status, stderr, (width, height) of the PNG or None)."""
    png = svg + ".png"
    r = subprocess.run(["rsvg-convert", "-o", png, svg], capture_output=True, text=True)
    size = None
    if r.returncode == 0 and os.path.exists(png):
        head = open(png, "rb").read(24)
        if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR":
            size = struct.unpack(">II", head[16:24])
    return r.returncode, r.stderr.strip(), size


run = Run("rsvg_renders_svg.py")
svgs = [m["file"] for m in run.meshes([".svg"])]
for svg in svgs:
    name = os.path.basename(svg)
    status, err, size = render(svg)
    run.check(status == 0 and err == "", f"{name}: rsvg-convert exited {status}: {err}")
    declared = re.search(r'<svg[^>]* width="([0-9.]+)" height="([0-9.]+)"', open(svg).read())
    run.check(declared is not None, f"{name}: no width and height on the <svg> element")
    if declared and size:
        want = tuple(int(float(x) + 0.5) for x in declared.groups())
        run.check(all(abs(a - b) <= 1 for a, b in zip(size, want)),
                  f"{name}: rsvg-convert drew {size}, the SVG declares {want}")

# The validator bites: the first SVG cut in the middle of its paths.
truncated = run.path("truncated.svg")
text = open(svgs[0]).read()
open(truncated, "w").write(text[: len(text) // 2])
status, err, _ = render(truncated)
run.check(status != 0, f"rsvg-convert accepts the truncated {truncated}")

run.finish(f"rsvg_renders_svg: {len(svgs)} SVG files and a truncated one")
