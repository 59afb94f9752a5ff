#!/usr/bin/env bash
# Pictures of certified print slices (issue 16) of the bracket (examples/bracket.json) at
# σ = 1/4 mm: `cedar slice --layer 0.25 --start -3` cuts at the cell-centre planes, so layer i is
# the plane that `cedar render --axis 2 --slice i` draws. For the layers through the plate
# (z = 3.125, the bolt holes) and through the boss's cross hole (z = 8.125) it writes
#
#   slice_bracket_<i>_svg.png     that layer of the .svg stack, alone, rendered by rsvg-convert
#   slice_bracket_<i>_render.png  cedar render of the same plane of the CDR
#
# usage: examples/slice_pictures.sh [CEDAR_BINARY [OUTPUT_DIR]]
#   defaults: build/release/bin/cedar and docs/figures (relative to the repository).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
cedar="${1:-$repo/build/release/bin/cedar}"
out="${2:-$repo/docs/figures}"
if [[ ! -x "$cedar" ]]; then
  echo "slice_pictures.sh: cedar binary not found or not executable: $cedar" >&2
  exit 2
fi
command -v rsvg-convert >/dev/null || { echo "slice_pictures.sh: rsvg-convert not found" >&2; exit 2; }
mkdir -p "$out"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

"$cedar" make "$here/bracket.json" --sigma 0.25 -o "$work/k.cedar" >/dev/null
"$cedar" slice "$work/k.cedar" --layer 0.25 --start -3 -o "$work/k.svg" >/dev/null
for i in 24 44; do
  # One <g> of the stack, on white, 800 px wide.
  /usr/bin/python3 - "$work/k.svg" "$work/layer.svg" "$(printf 'layer_%04d' "$i")" <<'PY'
import sys
import xml.etree.ElementTree as ET
ET.register_namespace("", "http://www.w3.org/2000/svg")
tree = ET.parse(sys.argv[1])
root = tree.getroot()
for g in list(root.findall("{http://www.w3.org/2000/svg}g")):
    if g.get("id") != sys.argv[3]:
        root.remove(g)
assert len(root.findall("{http://www.w3.org/2000/svg}g")) == 1, sys.argv[3]
tree.write(sys.argv[2])
PY
  rsvg-convert -b white -w 800 "$work/layer.svg" -o "$out/slice_bracket_${i}_svg.png"
  "$cedar" render "$work/k.cedar" --axis 2 --slice "$i" -o "$out/slice_bracket_${i}_render.png" \
    >/dev/null
  echo "$out/slice_bracket_${i}_svg.png"
  echo "$out/slice_bracket_${i}_render.png"
done
