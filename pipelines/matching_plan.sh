# The matching plan of photos_to_flyaround.sh: which COLMAP matcher and which SIFT settings a
# capture gets, chosen from the photos alone (their count, names and EXIF GPS) before COLMAP runs,
# so that matching grows with the photo count, not with its square. `plan_capture` sets PLAN_*;
# `plan_describe` prints them; nothing here runs COLMAP.
# shellcheck shell=bash

# Every pair of photos up to this count: exhaustive matching is the most robust (any order, any
# overlap) and up to 40 photos costs at most about twice the sequential window below (pairs,
# exhaustive against sequential: 24 photos 276 against 193, 40 photos 780 against 377, 50 photos
# 1225 against 497, 120 photos 7140 against 1393); a pair costs the same either way (measured
# 0.4-0.5 s on the 2-core machine at 0.3 MP; the README's pipeline table).
PLAN_EXHAUSTIVE_MAX_PHOTOS=40
# The sequential window: each photo against the next 10 in name order, and the quadratic hops
# i+16, i+32, ... (COLMAP's defaults).
PLAN_SEQUENTIAL_OVERLAP=10
# Spatial and vocab-tree matching: each photo against its 20 nearest by GPS / most similar by the
# tree, at any distance (GPS scales differ by capture: a cap in metres would be tuned to one).
# The sequential window gives a photo about 11-15 partners; 20 allows for GPS error and for
# retrieval's misses (COLMAP's defaults, 50 and 100, are for thousands of photos: at 50 photos
# they are every pair).
PLAN_SPATIAL_NEIGHBOURS=20
PLAN_VOCAB_NEIGHBOURS=20
# Loop detection in sequential matching: every 10th photo against the 50 most similar by the
# tree (COLMAP's defaults: about 5 more pairs per photo).
PLAN_LOOP_PERIOD=10

# The photographs COLMAP's image reader takes from DIR (it descends into sub-folders; files of
# other kinds it skips), as paths relative to DIR in COLMAP's order (byte order), one per line.
plan_photo_names() {
  (cd "$1" && find . -type f ! -name '.*' \( -iname '*.jpg' -o -iname '*.jpeg' -o -iname '*.png' \
     -o -iname '*.tif' -o -iname '*.tiff' -o -iname '*.bmp' -o -iname '*.webp' -o -iname '*.ppm' \
     -o -iname '*.pgm' -o -iname '*.exr' -o -iname '*.jp2' \) | sed 's|^\./||' | LC_ALL=C sort)
}

# 1 when the names, in COLMAP's order, are one stem with a number that grows from photo to photo
# (DSC_0001.JPG, DSC_0002.JPG, ... or frame_0010.png, frame_0020.png): a camera numbers its photos
# in the order they were taken, and a capture is taken walking along the subject. Else 0.
plan_names_ordered() {
  # Reads every name even once one is out of order (`next`, not `exit`): closing the pipe early
  # would fail the writer with SIGPIPE under the callers' pipefail.
  LC_ALL=C awk '
    bad { next }
    {
      name = $0; sub(/\.[^.\/]*$/, "", name)
      if (!match(name, /[0-9]+$/)) { bad = 1; next }
      stem = substr(name, 1, RSTART - 1); number = substr(name, RSTART) + 0
      if (NR > 1 && (stem != first_stem || number <= last)) { bad = 1; next }
      if (NR == 1) first_stem = stem
      last = number
    }
    END { print (NR >= 2 && !bad) ? 1 : 0 }'
}

# How many of the photos (names on stdin, relative to DIR) carry a GPS position in their EXIF
# (latitude and longitude; COLMAP reads the same tags as position priors for spatial matching).
# One iinfo for all of them: it takes about a second to start.
plan_gps_count() {
  command -v iinfo >/dev/null || { echo 0; return; }
  { (cd "$1" && tr '\n' '\0' | xargs -0 iinfo -v 2>/dev/null) || true; } |
    awk '/^[^ \t]/ { n += lat && lon; lat = lon = 0; next }
         /^[ \t]+GPS:Latitude:/ { lat = 1 }
         /^[ \t]+GPS:Longitude:/ { lon = 1 }
         END { print n + (lat && lon) }'
}

# plan_capture IMAGES_DIR MATCHER VOCAB_TREE ROBUST: sets PLAN_PHOTOS, PLAN_ORDERED, PLAN_GPS,
# PLAN_MATCHER (exhaustive|sequential|spatial|vocab_tree), PLAN_LOOP (1: sequential with loop
# detection), PLAN_ROBUST (1: affine shape, domain-size pooling, guided matching; 0: plain SIFT;
# auto: plain, then the wide-baseline pass if plain leaves photos out), PLAN_WHY and
# PLAN_NOTE. MATCHER is auto or a forced matcher; ROBUST is auto, 0 or 1. Dies on a request the
# capture cannot serve (spatial without GPS, vocab without a tree).
plan_capture() {
  local dir=$1 matcher=$2 vocab=$3 robust=$4 names
  names=$(plan_photo_names "$dir")
  PLAN_PHOTOS=$(printf '%s\n' "$names" | grep -c . || true)
  PLAN_ORDERED=$({ printf '%s\n' "$names" | grep . || true; } | plan_names_ordered)
  # Parameter expansion, not `| head -n 1`: under pipefail, head closing the pipe before
  # printf has written it all fails the assignment with SIGPIPE (exit 141) now and then.
  PLAN_FIRST=${names%%$'\n'*}
  PLAN_LAST=${names##*$'\n'}
  PLAN_GPS=0 PLAN_GPS_READ=0
  local exhaustive_pairs=$((PLAN_PHOTOS * (PLAN_PHOTOS - 1) / 2))
  local small=0
  [ "$PLAN_PHOTOS" -le "$PLAN_EXHAUSTIVE_MAX_PHOTOS" ] && small=1
  # EXIF is read only where it can change the plan (one iinfo per photo).
  if [ "$matcher" = spatial ] || { [ "$matcher" = auto ] && [ $small = 0 ]; }; then
    PLAN_GPS_READ=1
    PLAN_GPS=$({ printf '%s\n' "$names" | grep . || true; } | plan_gps_count "$dir")
  fi
  PLAN_LOOP=0 PLAN_NOTE=""
  case "$matcher" in
    auto)
      if [ $small = 1 ]; then
        PLAN_MATCHER=exhaustive
        PLAN_WHY="$PLAN_PHOTOS photos, at most $PLAN_EXHAUSTIVE_MAX_PHOTOS: every pair ($exhaustive_pairs pairs)"
      elif [ "$PLAN_GPS" = "$PLAN_PHOTOS" ]; then
        PLAN_MATCHER=spatial
        PLAN_WHY="$PLAN_PHOTOS photos, more than $PLAN_EXHAUSTIVE_MAX_PHOTOS, all with EXIF GPS: each against its $PLAN_SPATIAL_NEIGHBOURS nearest"
      elif [ "$PLAN_ORDERED" = 1 ]; then
        PLAN_MATCHER=sequential
        PLAN_WHY="$PLAN_PHOTOS photos, more than $PLAN_EXHAUSTIVE_MAX_PHOTOS, numbered in order ($PLAN_FIRST ... $PLAN_LAST): each against the next $PLAN_SEQUENTIAL_OVERLAP and the quadratic hops"
      elif [ -n "$vocab" ]; then
        PLAN_MATCHER=vocab_tree
        PLAN_WHY="$PLAN_PHOTOS photos, more than $PLAN_EXHAUSTIVE_MAX_PHOTOS, not numbered in order, no GPS on every photo: each against the $PLAN_VOCAB_NEIGHBOURS most similar by the vocabulary tree"
      else
        PLAN_MATCHER=exhaustive
        PLAN_WHY="$PLAN_PHOTOS photos, more than $PLAN_EXHAUSTIVE_MAX_PHOTOS, but not numbered in order, without GPS on every photo and without --vocab-tree: every pair ($exhaustive_pairs pairs, growing with the square of the count)"
        PLAN_NOTE="give --vocab-tree FILE (a COLMAP vocabulary tree) or number the photos in capture order to match in time linear in the photo count"
      fi
      ;;
    exhaustive) PLAN_MATCHER=exhaustive; PLAN_WHY="--matcher exhaustive: every pair ($exhaustive_pairs pairs)" ;;
    sequential)
      PLAN_MATCHER=sequential
      PLAN_WHY="--matcher sequential: each against the next $PLAN_SEQUENTIAL_OVERLAP in name order and the quadratic hops"
      ;;
    spatial)
      [ "$PLAN_GPS" -gt 0 ] || die "--matcher spatial: none of the $PLAN_PHOTOS photos in $dir carries a GPS position in its EXIF"
      PLAN_MATCHER=spatial
      PLAN_WHY="--matcher spatial: each against its $PLAN_SPATIAL_NEIGHBOURS nearest by EXIF GPS ($PLAN_GPS of $PLAN_PHOTOS photos carry one)"
      ;;
    vocab)
      [ -n "$vocab" ] || die "--matcher vocab needs --vocab-tree FILE (a COLMAP vocabulary tree; none is bundled)"
      PLAN_MATCHER=vocab_tree
      PLAN_WHY="--matcher vocab: each against the $PLAN_VOCAB_NEIGHBOURS most similar by the vocabulary tree"
      ;;
    *) die "--matcher: '$matcher' is not one of exhaustive, sequential, spatial, vocab, auto" ;;
  esac
  if [ "$PLAN_MATCHER" = sequential ]; then
    if [ -n "$vocab" ]; then
      PLAN_LOOP=1
      PLAN_WHY="$PLAN_WHY; loop detection every $PLAN_LOOP_PERIOD photos by the vocabulary tree"
    else
      PLAN_WHY="$PLAN_WHY; no loop detection (it needs --vocab-tree FILE)"
    fi
  fi
  # The wide-baseline settings (affine shape, domain-size pooling, guided matching) pay only where
  # plain SIFT leaves photos out, and cost the most per pair where photos are large (lund_door's
  # 2.5 MP: matching over 6 times longer; README): by default plain SIFT runs first and a second
  # pass with them follows when it leaves photos out (the same pairs: it grows as the plan does).
  PLAN_ROBUST=$robust
}

# The plan, one line each, as the log states it.
plan_describe() {
  local ordered=no gps
  [ "$PLAN_ORDERED" = 1 ] && ordered=yes
  if [ "$PLAN_GPS_READ" = 1 ]; then
    gps="$PLAN_GPS with EXIF GPS"
  else
    gps="EXIF GPS not read (the plan does not depend on it)"
  fi
  echo "plan: $PLAN_PHOTOS photos; numbered in order: $ordered; $gps"
  echo "plan: matcher $PLAN_MATCHER ($PLAN_WHY)"
  local caps="at most $PLAN_MAX_FEATURES features per photo of at most $PLAN_MAX_IMAGE_SIZE px"
  local wide="affine shape, domain-size pooling and guided matching"
  if [ "$PLAN_ROBUST" = 1 ]; then
    echo "plan: SIFT with $wide; $caps"
  elif [ "$PLAN_ROBUST" = auto ]; then
    echo "plain SIFT, then SIFT with $wide if plain leaves photos out; $caps" | sed 's/^/plan: /'
  else
    echo "plan: plain SIFT; $caps"
  fi
  if [ -n "$PLAN_NOTE" ]; then echo "plan: note: $PLAN_NOTE"; fi
  return 0
}
