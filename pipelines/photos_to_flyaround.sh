#!/usr/bin/env bash
# Photos to fly-around: COLMAP on the CPU (features, matching, mapping), the largest model, a proxy
# (fitted by `vdtm proxy` unless --mesh is given), and `vdtm flyaround`.
#
#   pipelines/photos_to_flyaround.sh IMAGES_DIR OUT_DIR [--mesh M] [--sequential]
#       [--multi-camera] [--camera-model MODEL] [--camera-params P] [--plain-sift]
#       [--relief | --no-relief] [-- FLYAROUND_OPTIONS...]
#
# Features use COLMAP's settings for wide baselines (affine shape, domain-size pooling, guided
# matching) unless --plain-sift; --camera-params passes known intrinsics ("f,cx,cy,k" for
# SIMPLE_RADIAL) to COLMAP instead of guessing them from EXIF.
#
# --mesh takes any PLY or OBJ as it is, COLMAP's dense meshes included (meshed-poisson.ply,
# meshed-delaunay.ply: millions of faces, colours and normals; `vdtm flyaround` drops what no
# photo sees and simplifies the rest, --mesh-faces). A mesh lies in the frame of the model it
# was made from: when M sits in COLMAP's dense workspace (M's folder holds images/ and a model in
# sparse/), that workspace is rendered as it is, undistorted photos and model included, and no
# COLMAP step runs here; any other mesh must be in the frame of the model made here.
#
# The fitted proxy is refined by model-based stereo (`vdtm relief`: the recesses, reliefs and
# mouldings the photos agree on) into relief.ply, which is rendered: on by default, as it paid off
# in every measurement (held-out covered PSNR +1.6 dB on the synthetic capture, leave-one-out
# +2.7 dB on lund_door; docs/relief.md); --no-relief renders the planes. A --mesh is rendered as
# it is unless --relief asks for the refinement.
#
# OUT_DIR becomes a COLMAP workspace (database.db, sparse/N, proxy.ply, logs/) that vdtm reads with
# --images IMAGES_DIR. Every exit code is checked; a failure names its step and leaves the
# workspace. Re-running reuses the steps that finished (delete OUT_DIR/.state to redo them).
set -euo pipefail
SCRIPT_NAME=photos_to_flyaround
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

usage() { sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 2 ] || usage
IMAGES=$(cd "$1" 2>/dev/null && pwd) || die "$1: images folder not found"
OUT=$2
shift 2
RELIEF=auto MESH="" MATCHER=exhaustive SINGLE_CAMERA=1 CAMERA_MODEL=SIMPLE_RADIAL CAMERA_PARAMS="" ROBUST=1
FLY_ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --mesh) MESH=$(realpath "$2") || die "$2: mesh not found"; shift 2 ;;
    --sequential) MATCHER=sequential; shift ;;
    --multi-camera) SINGLE_CAMERA=0; shift ;;
    --camera-model) CAMERA_MODEL=$2; shift 2 ;;
    --camera-params) CAMERA_PARAMS=$2; shift 2 ;;
    --plain-sift) ROBUST=0; shift ;;
    --relief) RELIEF=1; shift ;;
    --no-relief) RELIEF=0; shift ;;
    --) shift; FLY_ARGS=("$@"); break ;;
    -h|--help) usage ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[ -n "$(ls -A "$IMAGES")" ] || die "$IMAGES: no photographs"
VDTM_BIN=$(vdtm_binary)

# A mesh of COLMAP's dense workspace: that workspace is the project (its frame is the mesh's).
if [ -n "$MESH" ]; then
  DENSE=$(dirname "$MESH")
  if [ -d "$DENSE/images" ] && { [ -f "$DENSE/sparse/cameras.bin" ] || [ -f "$DENSE/sparse/cameras.txt" ]; }; then
    mkdir -p "$OUT/logs" "$OUT/.state"
    OUT=$(cd "$OUT" && pwd)
    STATE_DIR="$OUT/.state"
    echo "$SCRIPT_NAME: $MESH lies in COLMAP's dense workspace $DENSE; rendering that workspace"
    VIDEO="$OUT/flyaround.mp4"
    rm -f "$STATE_DIR/flyaround.done"
    run_step flyaround "$OUT/logs/flyaround.log" \
      "$VDTM_BIN" flyaround "$DENSE" --mesh "$MESH" -o "$VIDEO" ${FLY_ARGS[@]+"${FLY_ARGS[@]}"}
    tail -n 2 "$OUT/logs/flyaround.log"
    echo "$SCRIPT_NAME: video $VIDEO"
    exit 0
  fi
fi
command -v colmap >/dev/null || die "colmap not found (cmake/setup.sh installs it)"

mkdir -p "$OUT/logs" "$OUT/.state"
OUT=$(cd "$OUT" && pwd)
STATE_DIR="$OUT/.state"
export QT_QPA_PLATFORM=offscreen  # COLMAP without a display

feature_args=(--ImageReader.single_camera "$SINGLE_CAMERA" --ImageReader.camera_model "$CAMERA_MODEL"
              --SiftExtraction.use_gpu 0)
match_args=(--SiftMatching.use_gpu 0)
mapper_args=()
[ -n "$CAMERA_PARAMS" ] && feature_args+=(--ImageReader.camera_params "$CAMERA_PARAMS")
if [ "$ROBUST" = 1 ]; then
  feature_args+=(--SiftExtraction.estimate_affine_shape 1 --SiftExtraction.domain_size_pooling 1)
  match_args+=(--SiftMatching.guided_matching 1)
  # Fewer inliers per photo across wide baselines: COLMAP's defaults (30, ratio 0.25) split the
  # synthetic ring into two models in 3 of 3 mapper runs, these in none.
  mapper_args+=(--Mapper.abs_pose_min_num_inliers 15 --Mapper.abs_pose_min_inlier_ratio 0.15)
fi
run_step features "$OUT/logs/features.log" \
  colmap feature_extractor --database_path "$OUT/database.db" --image_path "$IMAGES" "${feature_args[@]}"
run_step matching "$OUT/logs/matching.log" \
  colmap "${MATCHER}_matcher" --database_path "$OUT/database.db" "${match_args[@]}"
mkdir -p "$OUT/sparse"
run_step mapper "$OUT/logs/mapper.log" \
  colmap mapper --database_path "$OUT/database.db" --image_path "$IMAGES" --output_path "$OUT/sparse" \
    ${mapper_args[@]+"${mapper_args[@]}"}

# The largest model: the one with the most registered images (images.bin starts with the count).
best="" best_count=-1
for model in "$OUT"/sparse/*/; do
  [ -f "$model/images.bin" ] || continue
  count=$(od -An -t u8 -N 8 "$model/images.bin" | tr -d ' ')
  if [ "$count" -gt "$best_count" ]; then best=${model%/}; best_count=$count; fi
done
[ -n "$best" ] || die "COLMAP registered no model; see $OUT/logs/mapper.log"
total=$(find "$IMAGES" -maxdepth 1 -type f | wc -l)
echo "$SCRIPT_NAME: model $best registers $best_count of $total photos"

if [ -n "$MESH" ]; then
  PROXY=$MESH
else
  PROXY="$OUT/proxy.ply"
  run_step proxy "$OUT/logs/proxy.log" \
    "$VDTM_BIN" proxy "$OUT" --images "$IMAGES" --sparse "$best" -o "$PROXY"
fi
if [ "$RELIEF" = 1 ] || { [ "$RELIEF" = auto ] && [ -z "$MESH" ]; }; then
  run_step relief "$OUT/logs/relief.log" \
    "$VDTM_BIN" relief "$OUT" --images "$IMAGES" --sparse "$best" --mesh "$PROXY" -o "$OUT/relief.ply"
  grep -E '^(moved|by|time) ' "$OUT/logs/relief.log" || true
  PROXY="$OUT/relief.ply"
fi

VIDEO="$OUT/flyaround.mp4"
rm -f "$STATE_DIR/flyaround.done"  # flyaround resumes by itself, frame by frame
run_step flyaround "$OUT/logs/flyaround.log" \
  "$VDTM_BIN" flyaround "$OUT" --images "$IMAGES" --sparse "$best" --mesh "$PROXY" -o "$VIDEO" \
    ${FLY_ARGS[@]+"${FLY_ARGS[@]}"}
tail -n 1 "$OUT/logs/flyaround.log"
echo "$SCRIPT_NAME: video $VIDEO"
