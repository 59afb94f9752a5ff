#!/usr/bin/env bash
# Pictures of meshes for the README and docs, rendered by a real viewer (F3D, VTK-based) without
# a screen: under `xvfb-run -a` when there is no $DISPLAY. Each mesh is made by cedar (make, mesh)
# from an example scene and drawn from a fixed camera, so the pictures show what `cedar mesh`
# writes:
#
#   mesh_bracket_cdr.png  examples/bracket.json, CDR at 4 cells per mm (δ = 2σ, 8 bits), marching
#                         simplices: the plate, the two bolt holes and the cross hole through the
#                         boss (seen from the front left, 240° in plan, looking down ~30°)
#   mesh_bracket_bir.png  the same bracket as a BIR at 2 cells per mm, seed Alg 10: the cell faces
#   mesh_bracket_adaptive.png  (issue 14) the same CDR's certified adaptive mesh (cedar mesh
#                         --adaptive), its triangle edges drawn
#
# usage: examples/mesh_pictures.sh [CEDAR_BINARY [OUTPUT_DIR]]
#   CEDAR_BINARY defaults to build/release/bin/cedar, OUTPUT_DIR to docs/figures (both relative
#   to the repository). Needs f3d, and xvfb-run (xvfb, xauth) without a display
#   (scripts/install-deps.sh installs them). Meshes go to a temporary directory that is removed.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
cedar="${1:-$repo/build/release/bin/cedar}"
out="${2:-$repo/docs/figures}"

if [[ ! -x "$cedar" ]]; then
  echo "mesh_pictures.sh: cedar binary not found or not executable: $cedar" >&2
  exit 2
fi
if ! command -v f3d >/dev/null; then
  echo "mesh_pictures.sh: f3d not found (Debian package f3d)" >&2
  exit 2
fi
viewer=(f3d)
if [[ -z "${DISPLAY:-}" ]]; then
  if ! command -v xvfb-run >/dev/null; then
    echo "mesh_pictures.sh: no display and no xvfb-run (Debian packages xvfb, xauth)" >&2
    exit 2
  fi
  viewer=(xvfb-run -a f3d)
fi
mkdir -p "$out"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# picture MESH NAME [F3D OPTIONS]: draws MESH into $out/NAME.png. The camera looks at the bracket's centre
# (20, 12, 5) from 60 mm away, 240° in plan, at height 0.62·60 (z up); light blue on white,
# anti-aliased (FXAA), ambient occlusion (SSAO).
picture() {
  "${viewer[@]}" "$1" --output="$out/$2.png" --resolution=900,560 --up=+Z \
    --camera-focal-point=20,12,5 --camera-position=-10,-39.96,42.2 \
    --color=0.55,0.7,0.9 --bg-color=1,1,1 --fxaa --ssao --quiet "${@:3}"
  echo "$out/$2.png"
}

"$cedar" make "$here/bracket.json" --res 4 -o "$work/bracket_cdr.cedar" >/dev/null
"$cedar" mesh "$work/bracket_cdr.cedar" -o "$work/bracket_cdr.stl" >/dev/null
picture "$work/bracket_cdr.stl" mesh_bracket_cdr
"$cedar" mesh "$work/bracket_cdr.cedar" -o "$work/bracket_adaptive.stl" --adaptive >/dev/null
picture "$work/bracket_adaptive.stl" mesh_bracket_adaptive --edges

"$cedar" make "$here/bracket.json" --res 2 --kind bir -o "$work/bracket_bir.cedar" >/dev/null
"$cedar" mesh "$work/bracket_bir.cedar" -o "$work/bracket_bir.ply" >/dev/null
picture "$work/bracket_bir.ply" mesh_bracket_bir
