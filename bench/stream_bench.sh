#!/bin/sh
# Issue 17 benchmark: streaming `cedar make` of the test ball (examples/ball.json, δ = 2σ, b = 8)
# on 2 threads at 1/σ = 128 and 256 (and 512 with STREAM_BENCH_512=1: 8192³ cells), with the
# peak RSS and wall time of /usr/bin/time -v; then, on the biggest file, `cedar info` (header
# only) and `cedar dump --region` of a 64³ box near the surface: bytes read / file size.
#
#   bench/stream_bench.sh [CEDAR [WORK_DIR]]     (default build/release/bin/cedar, /tmp)
#
# Prints one line per run and `ratio` lines against the goals of issue 17 (read_region ≤ 1 % of
# the file, info < 1 s). Timings are of this machine, with whatever else runs on it.
set -eu
CEDAR=${1:-build/release/bin/cedar}
WORK=${2:-/tmp}
HERE=$(cd "$(dirname "$0")/.." && pwd)
BALL="$HERE/examples/ball.json"
RESOLUTIONS="128 256"
[ "${STREAM_BENCH_512:-0}" = 1 ] && RESOLUTIONS="$RESOLUTIONS 512"
LIMIT=${STREAM_BENCH_LIMIT:-2G}
echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.1f GB", $2 / 1e6}' /proc/meminfo), load $(cut -d' ' -f1-3 /proc/loadavg)"
big=""
for r in $RESOLUTIONS; do
  out="$WORK/stream_bench_$r.cedar"
  /usr/bin/time -v "$CEDAR" make "$BALL" --res "$r" --stream --memory-limit "$LIMIT" --threads 2 \
    -o "$out" > "$WORK/stream_bench_$r.out" 2> "$WORK/stream_bench_$r.time"
  peak=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$WORK/stream_bench_$r.time")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$WORK/stream_bench_$r.time")
  size=$(stat -c %s "$out")
  echo "make res=$r threads=2 stream limit=$LIMIT: wall $wall, peak RSS $((peak / 1024)) MiB, file $size bytes"
  big=$out
  bigres=$r
done
# info: the header alone.
start=$(date +%s.%N)
"$CEDAR" info "$big" --json > "$WORK/stream_bench_info.json"
end=$(date +%s.%N)
info_s=$(echo "$end - $start" | bc)
echo "info res=$bigres: $info_s s, bytes_read $(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['bytes_read'])" "$WORK/stream_bench_info.json")"
echo "ratio info_seconds res=$bigres $info_s (goal < 1)"
# A 64³ box at the ball's surface (x from the centre + radius), so its chunks are tiled.
n=$((16 * bigres))
x0=$((13 * bigres - 32)); y0=$((n / 2 - 32)); z0=$((n / 2 - 32))
"$CEDAR" dump "$big" --json --region "$x0,$y0,$z0,$((x0 + 64)),$((y0 + 64)),$((z0 + 64))" \
  > "$WORK/stream_bench_dump.json"
/usr/bin/python3 - "$WORK/stream_bench_dump.json" "$big" <<'PY'
import json, os, sys
d = json.load(open(sys.argv[1]))
size = os.path.getsize(sys.argv[2])
band = sum(1 for v in d["values"] if abs(v) < (d["m"] or 1))
print(f"read_region 64^3 at the surface: {d['bytes_read']} of {size} bytes, {band} band cells")
print(f"ratio region_bytes_read/file {d['bytes_read'] / size:.5f} (goal <= 0.01)")
PY
