#!/usr/bin/env bash
# Photos to fly-around: COLMAP on the CPU (features, matching, mapping), the largest model, a proxy
# (fitted by `vdtm proxy` unless --mesh is given), and `vdtm flyaround`.
#
#   pipelines/photos_to_flyaround.sh IMAGES_DIR OUT_DIR [--mesh M]
#       [--matcher auto|exhaustive|sequential|spatial|vocab] [--vocab-tree FILE] [--print-plan]
#       [--plain-sift | --robust-sift] [--max-image-size PX] [--max-features N]
#       [--multi-camera] [--camera-model MODEL] [--camera-params P] [--relief | --no-relief]
#       [-- FLYAROUND_OPTIONS...]
#
# Matching follows a plan chosen from the photos and stated in the log (--print-plan prints it
# and stops; pipelines/matching_plan.sh has the rules): every pair up to 40 photos; above that the
# nearest by EXIF GPS when every photo carries one (spatial), else a window along the names when
# they are numbered in order (sequential; with --vocab-tree also loop detection), else the most
# similar by --vocab-tree FILE (a COLMAP vocabulary tree; none is bundled), else every pair with a
# note. --matcher forces a matcher (--sequential is --matcher sequential). Plain SIFT runs first;
# when it leaves photos out, a second pass uses COLMAP's settings for wide baselines (affine
# shape, domain-size pooling, guided matching); --plain-sift / --robust-sift force either. Every photo is read at most
# --max-image-size px (1600) on its long side for at most --max-features (4096) features
# (COLMAP's "medium" quality; its defaults are 3200 and 8192). When a matcher other than
# exhaustive leaves photos out of the model, each of them is matched against every photo and the
# mapper runs again, if that adds no more pairs than the plan matched (else the log says why not).
# --camera-params passes known intrinsics ("f,cx,cy,k" for SIMPLE_RADIAL) to COLMAP instead of
# guessing them from EXIF.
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
source "$(dirname "${BASH_SOURCE[0]}")/matching_plan.sh"

usage() { sed -n '2,41p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 2 ] || usage
IMAGES=$(cd "$1" 2>/dev/null && pwd) || die "$1: images folder not found"
OUT=$2
shift 2
RELIEF=auto MESH="" MATCHER=auto VOCAB_TREE="" ROBUST=auto PRINT_PLAN=0 SINGLE_CAMERA=1
CAMERA_MODEL=SIMPLE_RADIAL CAMERA_PARAMS=""
# Features per photo and its size bound the cost of a photo (extraction) and of a pair (matching
# compares every feature with every feature): COLMAP's defaults are 8192 and 3200 px.
PLAN_MAX_FEATURES=4096 PLAN_MAX_IMAGE_SIZE=1600
FLY_ARGS=()
# The value of option $1, or an error naming it when there is none.
value_of() { [ $# -ge 2 ] && [ -n "$2" ] || die "$1 needs a value (see --help)"; echo "$2"; }
positive_int() { [[ "$2" =~ ^[1-9][0-9]*$ ]] || die "$1: '$2' is not a positive whole number"; echo "$2"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --mesh) MESH=$(value_of "$@"); MESH=$(realpath "$MESH") || die "$MESH: mesh not found"; shift 2 ;;
    --matcher) MATCHER=$(value_of "$@"); shift 2 ;;
    --sequential) MATCHER=sequential; shift ;;
    --vocab-tree)
      VOCAB_TREE=$(value_of "$@")
      [ -f "$VOCAB_TREE" ] && [ -r "$VOCAB_TREE" ] || die "--vocab-tree: $VOCAB_TREE: no such readable file"
      VOCAB_TREE=$(realpath "$VOCAB_TREE"); shift 2 ;;
    --print-plan) PRINT_PLAN=1; shift ;;
    --multi-camera) SINGLE_CAMERA=0; shift ;;
    --camera-model) CAMERA_MODEL=$(value_of "$@"); shift 2 ;;
    --camera-params) CAMERA_PARAMS=$(value_of "$@"); shift 2 ;;
    --plain-sift) ROBUST=0; shift ;;
    --robust-sift) ROBUST=1; shift ;;
    --max-image-size) PLAN_MAX_IMAGE_SIZE=$(positive_int "$1" "$(value_of "$@")"); shift 2 ;;
    --max-features) PLAN_MAX_FEATURES=$(positive_int "$1" "$(value_of "$@")"); shift 2 ;;
    --relief) RELIEF=1; shift ;;
    --no-relief) RELIEF=0; shift ;;
    --) shift; FLY_ARGS=("$@"); break ;;
    -h|--help) usage ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
# The plan (and any refusal of a flag) before anything is written.
plan_capture "$IMAGES" "$MATCHER" "$VOCAB_TREE" "$ROBUST"
[ "$PLAN_PHOTOS" -gt 0 ] || die "$IMAGES: no photographs"
if [ "$PRINT_PLAN" = 1 ]; then
  plan_describe | sed "s/^/$SCRIPT_NAME: /"
  exit 0
fi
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

plan_describe >"$OUT/logs/plan.log"
sed "s/^/$SCRIPT_NAME: /" "$OUT/logs/plan.log"
# A workspace keeps the plan it was made with: features and matches of another plan would be
# reused silently.
if [ -f "$STATE_DIR/plan" ] && ! cmp -s "$STATE_DIR/plan" "$OUT/logs/plan.log"; then
  die "$OUT was made with another plan ($STATE_DIR/plan); use a new OUT_DIR, or delete $OUT/.state and $OUT/database.db to redo it"
fi
cp "$OUT/logs/plan.log" "$STATE_DIR/plan"

# sift_settings ROBUST: the matching and mapper options of a pass (SIFT_MATCH_ARGS,
# SIFT_MAPPER_ARGS), the wide-baseline ones when ROBUST is 1.
sift_settings() {
  SIFT_MATCH_ARGS=(--SiftMatching.use_gpu 0) SIFT_MAPPER_ARGS=()
  if [ "$1" = 1 ]; then
    SIFT_MATCH_ARGS+=(--SiftMatching.guided_matching 1)
    # Fewer inliers per photo across wide baselines: COLMAP's defaults (30, ratio 0.25) split the
    # synthetic ring into two models in 3 of 3 mapper runs, these in none.
    SIFT_MAPPER_ARGS+=(--Mapper.abs_pose_min_num_inliers 15 --Mapper.abs_pose_min_inlier_ratio 0.15)
  fi
}

# colmap_steps ROBUST [SUFFIX]: features, matching and mapping into $OUT/database.db and
# $OUT/sparse, with the wide-baseline SIFT when ROBUST is 1; the steps are named with SUFFIX
# (their markers and logs). A mapper that finds no model stops the script unless MAPPER_MAY_FAIL
# is 1.
colmap_steps() {
  local robust=$1 suffix=${2:-}
  local feature_args=(--ImageReader.single_camera "$SINGLE_CAMERA" --ImageReader.camera_model "$CAMERA_MODEL"
                      --SiftExtraction.use_gpu 0 --SiftExtraction.max_image_size "$PLAN_MAX_IMAGE_SIZE"
                      --SiftExtraction.max_num_features "$PLAN_MAX_FEATURES")
  local match_args mapper_args
  [ -n "$CAMERA_PARAMS" ] && feature_args+=(--ImageReader.camera_params "$CAMERA_PARAMS")
  if [ "$robust" = 1 ]; then
    feature_args+=(--SiftExtraction.estimate_affine_shape 1 --SiftExtraction.domain_size_pooling 1)
  fi
  sift_settings "$robust"
  match_args=("${SIFT_MATCH_ARGS[@]}")
  mapper_args=(${SIFT_MAPPER_ARGS[@]+"${SIFT_MAPPER_ARGS[@]}"})
  case "$PLAN_MATCHER" in
    sequential)
      match_args+=(--SequentialMatching.overlap "$PLAN_SEQUENTIAL_OVERLAP" --SequentialMatching.quadratic_overlap 1)
      if [ "$PLAN_LOOP" = 1 ]; then
        match_args+=(--SequentialMatching.loop_detection 1 --SequentialMatching.loop_detection_period "$PLAN_LOOP_PERIOD"
                     --SequentialMatching.vocab_tree_path "$VOCAB_TREE")
      fi ;;
    spatial)
      match_args+=(--SpatialMatching.is_gps 1 --SpatialMatching.ignore_z 1
                   --SpatialMatching.max_num_neighbors "$PLAN_SPATIAL_NEIGHBOURS" --SpatialMatching.max_distance 1e12) ;;
    vocab_tree)
      match_args+=(--VocabTreeMatching.vocab_tree_path "$VOCAB_TREE" --VocabTreeMatching.num_images "$PLAN_VOCAB_NEIGHBOURS") ;;
  esac
  run_step "features$suffix" "$OUT/logs/features$suffix.log" \
    colmap feature_extractor --database_path "$OUT/database.db" --image_path "$IMAGES" "${feature_args[@]}"
  run_step "matching$suffix" "$OUT/logs/matching$suffix.log" \
    colmap "${PLAN_MATCHER}_matcher" --database_path "$OUT/database.db" "${match_args[@]}"
  mkdir -p "$OUT/sparse"
  # The mapper exits 1 when it finds no initial pair: with a second pass to come, that is a
  # model of no photos.
  RUN_STEP_MAY_FAIL=$MAPPER_MAY_FAIL run_step "mapper$suffix" "$OUT/logs/mapper$suffix.log" \
    colmap mapper --database_path "$OUT/database.db" --image_path "$IMAGES" --output_path "$OUT/sparse" \
      ${mapper_args[@]+"${mapper_args[@]}"}
}

# The largest model in DIR (default $OUT/sparse): the one with the most registered images
# (images.bin starts with the count), into best and best_count ("" and 0 when there is none).
largest_model() {
  best="" best_count=0
  local model count
  for model in "${1:-$OUT/sparse}"/*/; do
    [ -f "$model/images.bin" ] || continue
    count=$(od -An -t u8 -N 8 "$model/images.bin" | tr -d ' ')
    if [ "$count" -gt "$best_count" ]; then best=${model%/}; best_count=$count; fi
  done
}

total=$PLAN_PHOTOS
if [ "$PLAN_ROBUST" = auto ]; then
  # Plain SIFT first; the wide-baseline settings only where it leaves photos out (they cost the
  # most per pair: README's pipeline table). The larger model of the two passes is kept.
  MAPPER_MAY_FAIL=1 colmap_steps 0
  largest_model "$OUT/plain_sift/sparse"
  [ -n "$best" ] || largest_model
  if [ "$best_count" -lt "$total" ]; then
    echo "$SCRIPT_NAME: plain SIFT registers $best_count of $total photos; again with affine shape, domain-size pooling and guided matching (plain results in $OUT/plain_sift)"
    if [ ! -d "$OUT/plain_sift" ]; then
      mkdir "$OUT/plain_sift"
      mv "$OUT/database.db" "$OUT/sparse" "$OUT/plain_sift/"
    fi
    MAPPER_MAY_FAIL=0 colmap_steps 1 _robust
    largest_model "$OUT/plain_sift/sparse"
    plain_best=$best plain_count=$best_count
    largest_model
    if [ "$plain_count" -gt "$best_count" ]; then
      echo "$SCRIPT_NAME: the plain pass registered more ($plain_count); keeping its model"
      best=$plain_best best_count=$plain_count
    fi
  fi
else
  MAPPER_MAY_FAIL=0 colmap_steps "$PLAN_ROBUST"
  largest_model
fi
[ -n "$best" ] || die "COLMAP registered no model; see $OUT/logs/mapper.log"
echo "$SCRIPT_NAME: model $best registers $best_count of $total photos"

# complete_registration DB ROBUST: the photos a matcher other than exhaustive left out of the
# model $best are matched against every photo (a pair list; COLMAP skips the pairs matched
# already) and the mapper runs again, when that adds no more pairs than DB holds (the matching
# time at most doubles); the larger model is kept. Sequential matching leaves out a photo whose
# neighbours in name order share too little with it (50 synthetic photos on two rings: the far
# side of the upper ring, 7 photos).
complete_registration() {
  local db=$1 robust=$2 dir="$OUT/completion"
  mkdir -p "$dir/model_txt"
  sqlite3 "$db" "SELECT name FROM images;" | LC_ALL=C sort > "$dir/photos.txt"
  colmap model_converter --input_path "$best" --output_path "$dir/model_txt" --output_type TXT \
    > "$OUT/logs/completion_model.log" 2>&1 || die "colmap model_converter failed; see $OUT/logs/completion_model.log"
  # images.txt: two lines per image, the first "ID QW QX QY QZ TX TY TZ CAMERA_ID NAME".
  awk '!/^#/ && ++n % 2 == 1 { for (i = 0; i < 9; ++i) sub(/^[^ ]+ /, ""); print }' "$dir/model_txt/images.txt" |
    LC_ALL=C sort > "$dir/registered.txt"
  LC_ALL=C comm -23 "$dir/photos.txt" "$dir/registered.txt" > "$dir/left_out.txt"
  local left photos matched pairs
  left=$(grep -c . "$dir/left_out.txt" || true)
  photos=$(grep -c . "$dir/photos.txt" || true)
  [ "$left" -gt 0 ] || return 0
  if grep -q ' ' "$dir/photos.txt"; then
    echo "$SCRIPT_NAME: $left photos left out; not matched again: a name holds a space, which COLMAP's pair lists cannot carry"
    return 0
  fi
  matched=$(sqlite3 "$db" "SELECT count(*) FROM matches;")  # the pairs matched, with or without matches
  pairs=$((left * (photos - 1) - left * (left - 1) / 2))
  if [ "$pairs" -gt "$matched" ]; then
    echo "$SCRIPT_NAME: $left photos left out; matching them against every photo would be $pairs pairs, more than the $matched the plan matched: not tried (give --vocab-tree FILE, or --matcher exhaustive)"
    return 0
  fi
  echo "$SCRIPT_NAME: $left photos left out; each against every photo ($pairs pairs), then the mapper again"
  # Each left-out photo against every photo, a pair of two left-out ones once.
  awk 'NR == FNR { left[$0] = 1; order[++u] = $0; next } { all[++n] = $0 }
       END { for (i = 1; i <= u; ++i) for (j = 1; j <= n; ++j)
               if (all[j] != order[i] && !((all[j] in left) && all[j] < order[i])) print order[i] " " all[j] }' \
    "$dir/left_out.txt" "$dir/photos.txt" > "$dir/pairs.txt"
  sift_settings "$robust"
  run_step matching_completion "$OUT/logs/matching_completion.log" \
    colmap matches_importer --database_path "$db" --match_list_path "$dir/pairs.txt" --match_type pairs \
      "${SIFT_MATCH_ARGS[@]}"
  mkdir -p "$dir/sparse"
  RUN_STEP_MAY_FAIL=1 run_step mapper_completion "$OUT/logs/mapper_completion.log" \
    colmap mapper --database_path "$db" --image_path "$IMAGES" --output_path "$dir/sparse" \
      ${SIFT_MAPPER_ARGS[@]+"${SIFT_MAPPER_ARGS[@]}"}
  local kept=$best kept_count=$best_count
  largest_model "$dir/sparse"
  if [ "$best_count" -gt "$kept_count" ]; then
    echo "$SCRIPT_NAME: model $best registers $best_count of $total photos"
  else
    echo "$SCRIPT_NAME: the mapper again registers $best_count; keeping $kept"
    best=$kept best_count=$kept_count
  fi
}
if [ "$best_count" -lt "$total" ] && [ "$PLAN_MATCHER" != exhaustive ]; then
  case "$best" in
    "$OUT/plain_sift/"*) complete_registration "$OUT/plain_sift/database.db" 0 ;;
    *) complete_registration "$OUT/database.db" "$( [ "$PLAN_ROBUST" = 0 ] && echo 0 || echo 1)" ;;
  esac
fi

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
