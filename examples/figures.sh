#!/usr/bin/env bash
# Regenerates the seed's 2-D figures (SPEC §8 "Pictures") of the disk r = 5 at (8, 8) in a
# 16 × 16 mm domain (examples/disk.json) with cedar make / convert / render:
#
#   fig1_2.png               Fig 1.2  BIR, σ = 1, with the true outline
#   fig1_3.png               Fig 1.3  CDR, σ = 1, δ = 2, m = 127 (the caption gives no δ: 2σ)
#   fig3_1_{a,b,c}.png       Fig 3.1  BIR at σ = 1, 1/2, 1/4, with the outline
#   fig3_2_{a,b,c}.png       Fig 3.2  TIR at σ = 1, 1/2, 1/4 (no outline, as in the caption)
#   fig6_1.png .. fig6_3.png Fig 6.1–6.3  CDR at σ = δ = 1, 1/2, 1/4, m = 127 (b = 8)
#   fig6_4.png               Fig 6.4  CDR σ = 1, δ = 2, m = 127
#   fig7_2_{left,right}.png  Fig 7.2  TIR σ = 1/4 (64²) → CDR σ = 1 (16²) by Alg 14, k = 4, δ = 2
#   fig8_1_{left,right}.png  Fig 8.1  CDR σ = 1 (16²), δ = 2 → TIR σ = 1/4 (64²) by Alg 15, k = 4
#
# usage: examples/figures.sh [CEDAR_BINARY [OUTPUT_DIR]]
#   CEDAR_BINARY defaults to build/release/bin/cedar, OUTPUT_DIR to docs/figures (both relative
#   to the repository). Intermediate .cedar files go to a temporary directory that is removed.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
cedar="${1:-$repo/build/release/bin/cedar}"
out="${2:-$repo/docs/figures}"
disk="$here/disk.json"

if [[ ! -x "$cedar" ]]; then
  echo "figures.sh: cedar binary not found or not executable: $cedar" >&2
  exit 2
fi
mkdir -p "$out"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

run() { "$cedar" "$@" >/dev/null; }
# render IMAGE NAME [--shape]: draws $work/IMAGE.cedar into $out/NAME.png.
render() {
  local image="$1" name="$2"
  shift 2
  run render "$work/$image.cedar" -o "$out/$name.png" "$@"
  echo "$out/$name.png"
}
with_outline=(--shape "$disk")

# Fig 1.2 and 3.1: BIR.
run make "$disk" -o "$work/bir1.cedar" --kind bir --sigma 1
run make "$disk" -o "$work/bir2.cedar" --kind bir --sigma 0.5
run make "$disk" -o "$work/bir4.cedar" --kind bir --sigma 0.25
render bir1 fig1_2 "${with_outline[@]}"
render bir1 fig3_1_a "${with_outline[@]}"
render bir2 fig3_1_b "${with_outline[@]}"
render bir4 fig3_1_c "${with_outline[@]}"

# Fig 3.2: TIR.
run make "$disk" -o "$work/tir1.cedar" --kind tir --sigma 1
run make "$disk" -o "$work/tir2.cedar" --kind tir --sigma 0.5
run make "$disk" -o "$work/tir4.cedar" --kind tir --sigma 0.25
render tir1 fig3_2_a
render tir2 fig3_2_b
render tir4 fig3_2_c

# Fig 6.1–6.3: CDR with δ = σ, m = 127; Fig 6.4 and 1.3: σ = 1, δ = 2.
run make "$disk" -o "$work/cdr1.cedar" --sigma 1 --delta 1 --bits 8
run make "$disk" -o "$work/cdr2.cedar" --sigma 0.5 --delta 0.5 --bits 8
run make "$disk" -o "$work/cdr4.cedar" --sigma 0.25 --delta 0.25 --bits 8
run make "$disk" -o "$work/cdr1d2.cedar" --sigma 1 --delta 2 --bits 8
render cdr1 fig6_1 "${with_outline[@]}"
render cdr2 fig6_2 "${with_outline[@]}"
render cdr4 fig6_3 "${with_outline[@]}"
render cdr1d2 fig6_4 "${with_outline[@]}"
render cdr1d2 fig1_3 "${with_outline[@]}"

# Fig 7.2: TIR σ = 1/4 → CDR σ = 1 (seed Alg 14, coarsening k = 4), m = 127, δ = 2.
run convert "$work/tir4.cedar" -o "$work/tir4_to_cdr.cedar" --to cdr --coarsen 4 --delta 2 \
  --bits 8
render tir4 fig7_2_left "${with_outline[@]}"
render tir4_to_cdr fig7_2_right "${with_outline[@]}"

# Fig 8.1: CDR σ = 1, δ = 2 → TIR σ = 1/4 (seed Alg 15, refinement k = 4).
run convert "$work/cdr1d2.cedar" -o "$work/cdr_to_tir4.cedar" --to tir --refine 4
render cdr1d2 fig8_1_left "${with_outline[@]}"
render cdr_to_tir4 fig8_1_right "${with_outline[@]}"
