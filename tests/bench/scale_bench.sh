#!/usr/bin/env bash
# Issue 13's scale benchmark: fly-around frames at 1280x720 under --memory-budget from a capture
# of many large photos, against a 24-photo capture of the same photo size, in one run.
# The captures are `vdtm synth` scenes at 640x480 whose photos are upsampled (oiiotool) to SIZE
# (bilinear, oiiotool --resample) and saved as JPEG, with the COLMAP cameras scaled to match;
# masks are dropped.
#   tests/bench/scale_bench.sh [WORK_DIR]      (defaults: /tmp/vdtm_scale)
#   PHOTOS=200 SIZE=5664x4248 BUDGET=2G FRAMES=16 VDTM=build/vdtm CAPTURES="24 200"
#   MAKE_ONLY=1 writes the captures and stops
# Prints per capture: cold time to first frame (empty cache: decode + prepare + frame), warm
# time to first frame (cache filled), steady ms per frame, and the peak RSS of each run.
set -euo pipefail
cd "$(dirname "$0")/../.."
work=${1:-/tmp/vdtm_scale}
vdtm=${VDTM:-build/vdtm}
size=${SIZE:-5664x4248}
budget=${BUDGET:-2G}
frames=${FRAMES:-16}
width=${size%x*}
mkdir -p "$work"

make_capture() {  # N DIR
  local n=$1 dir=$2
  if [ -f "$dir/done" ]; then return; fi
  rm -rf "$dir"
  if [ ! -f "$dir.base.done" ]; then
    rm -rf "$dir.base"
    "$vdtm" synth "$dir.base" --photos "$n" --size 640x480 --samples 1 --heldout 2 --blue 0 >/dev/null
    touch "$dir.base.done"
  fi
  mkdir -p "$dir/images" "$dir/sparse/0"
  cp "$dir.base/proxy.ply" "$dir/"
  local factor
  factor=$(echo "$width / 640" | bc -l)
  awk -v f="$factor" -v size="$size" 'BEGIN { split(size, s, "x") }
    /^#/ { print; next }
    { printf "%s %s %d %d", $1, $2, s[1], s[2]; for (i = 5; i <= NF; ++i) printf " %.10g", $i * f; printf "\n" }' \
    "$dir.base/sparse/0/cameras.txt" > "$dir/sparse/0/cameras.txt"
  # Image lines alternate with their 2-D points (x y point3D_id ...), whose pixels scale too.
  sed 's/\.png/.jpg/' "$dir.base/sparse/0/images.txt" |
    awk -v f="$factor" '/^#/ { print; next }
      { if (++line % 2 == 1) { print; next }
        out = ""
        for (i = 1; i + 2 <= NF; i += 3) out = out sprintf("%s%.6g %.6g %s", i > 1 ? " " : "", $i * f, $(i + 1) * f, $(i + 2))
        print out }' \
    > "$dir/sparse/0/images.txt"
  cp "$dir.base/sparse/0/points3D.txt" "$dir/sparse/0/"
  ls "$dir.base/images" | sed 's/\.png$//' |
    xargs -P "$(nproc)" -I{} oiiotool "$dir.base/images/{}.png" --resample "$size" --compression jpeg:92 -o "$dir/images/{}.jpg"
  rm -rf "$dir.base" "$dir.base.done"
  touch "$dir/done"
}

run() {  # LABEL ARGS... ; prints "LABEL wall_s peak_MB" and the summary line
  local label=$1
  shift
  /usr/bin/time -f "%e %M" -o "$work/time.txt" "$vdtm" "$@" > "$work/out.txt" 2> "$work/err.txt" || {
    cat "$work/err.txt"
    exit 1
  }
  read -r wall kb < "$work/time.txt"
  printf "  %-28s wall %7.2f s  peak RSS %6.0f MB  | %s\n" "$label" "$wall" "$((kb / 1024))" \
    "$(grep -h 'frames rendered' "$work/out.txt" || true)"
  grep -h "sources:" "$work/err.txt" | sed 's/^/      /' || true
}

for n in ${CAPTURES:-24 ${PHOTOS:-200}}; do
  dir="$work/capture_$n"
  make_capture "$n" "$dir"
  if [ "${MAKE_ONLY:-0}" = "1" ]; then continue; fi
  cache="$work/cache_$n"
  rm -rf "$cache" "$work/frames"
  mp=$(echo "$n * ${size/x/*} / 1000000" | bc)
  echo "capture: $n photos of $size ($mp MP in all), budget $budget, frames 1280x720"
  common=(flyaround "$dir" --path photos --size 1280x720 --memory-budget "$budget" --cache "$cache"
          --no-encode --overwrite --frames-dir "$work/frames" -o "$work/f.mp4")
  run "cold, first frame" "${common[@]}" --frames "$frames" --frames-range 0:1
  run "warm, first frame" "${common[@]}" --frames "$frames" --frames-range 0:1
  run "warm, $frames frames" "${common[@]}" --frames "$frames"
done
