#!/usr/bin/python3
"""Issue 16: `cedar slice` output read by another reader. Makes the bracket's CDR, slices it to
.svg and .cli with --json, and reads the SVG with Python's xml.etree: an <svg> root in the SVG
namespace with a viewBox in mm, one <g> per layer (as many as the .cli file's $$LAYERS, with the
same heights as its $$LAYER lines and as --json), each holding one closed subpath per contour
(outer + holes as --json counts them), the bolt-hole layers with two holes.

usage: read_layer_svg.py CEDAR_BINARY SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

NS = "{http://www.w3.org/2000/svg}"


def main():
    cedar, source = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as tmp:
        k = os.path.join(tmp, "k.cedar")
        subprocess.run([cedar, "make", os.path.join(source, "examples", "bracket.json"),
                        "--sigma", "0.4", "-o", k], check=True, stdout=subprocess.DEVNULL)
        svg = os.path.join(tmp, "k.svg")
        cli = os.path.join(tmp, "k.cli")
        report = json.loads(subprocess.run([cedar, "slice", k, "--layer", "0.5", "-o", svg,
                                            "--json"], check=True, capture_output=True,
                                           text=True).stdout)
        subprocess.run([cedar, "slice", k, "--layer", "0.5", "-o", cli], check=True,
                       stdout=subprocess.DEVNULL)
        root = ET.parse(svg).getroot()
        assert root.tag == NS + "svg", root.tag
        assert root.get("width").endswith("mm") and root.get("height").endswith("mm")
        assert len(root.get("viewBox").split()) == 4
        groups = root.findall(NS + "g")
        with open(cli) as f:
            lines = f.read().splitlines()
        count = int(next(l for l in lines if l.startswith("$$LAYERS/"))[9:])
        heights = [float(l[8:]) for l in lines if l.startswith("$$LAYER/")]
        assert len(groups) == count == len(heights) == len(report["layers"]), (
            len(groups), count, len(heights))
        two_holes = 0
        for i, (g, z, layer) in enumerate(zip(groups, heights, report["layers"])):
            assert g.get("id") == "layer_%04d" % i, g.get("id")
            assert float(g.get("data-z")) == z == layer["z"], (g.get("data-z"), z)
            paths = g.findall(NS + "path")
            contours = layer["outer"] + layer["holes"]
            if contours == 0:
                assert not paths
                continue
            assert len(paths) == 1
            d = paths[0].get("d")
            assert paths[0].get("fill-rule") == "nonzero"
            assert d.count("M") == d.count("Z") == contours, (d.count("M"), contours)
            assert d.rstrip().endswith("Z")
            if 1.8 <= z <= 4.2:
                assert layer["holes"] == 2, (z, layer)
                two_holes += 1
        assert two_holes >= 4, two_holes
    print("read_layer_svg: %d layers read back, %d through the bolt holes: ok" %
          (len(groups), two_holes))


if __name__ == "__main__":
    main()
