#!/usr/bin/env bash
# A fly-around on a Slurm cluster: one job prepares the photos (`vdtm prepare`) into a cache on
# the shared file system, a job array depending on it renders the shards, a dependent job encodes.
#
#   pipelines/slurm_flyaround.sh PROJECT OUT.mp4 [--shards N] [--cache DIR] [-- FLYAROUND_OPTIONS...]
#
# Submit from a node that sees PROJECT, OUT's folder and vdtm at the same paths as the compute
# nodes. Extra sbatch options go in $SBATCH_ARGS (e.g. "--partition=cpu --time=02:00:00").
# --cache defaults to OUT_sources beside OUT.
set -euo pipefail
SCRIPT_NAME=slurm_flyaround
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

usage() { sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 2 ] || usage
PROJECT=$(realpath "$1") || die "$1: project not found"
OUT=$(realpath -m "$2")
shift 2
SHARDS=16 CACHE=""
FLY_ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) SHARDS=$2; shift 2 ;;
    --cache) CACHE=$(realpath -m "$2"); shift 2 ;;
    --) shift; FLY_ARGS=("$@"); break ;;
    -h|--help) usage ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
command -v sbatch >/dev/null || die "sbatch not found: run this on a Slurm submit node"
VDTM_BIN=$(realpath "$(vdtm_binary)")
mkdir -p "$(dirname "$OUT")/slurm_logs"
[ -n "$CACHE" ] || CACHE="${OUT%.*}_sources"
FLY_ARGS+=(--cache "$CACHE")
quoted_args=$(printf ' %q' ${FLY_ARGS[@]+"${FLY_ARGS[@]}"})
mapfile -t PREPARE_ARGS < <(prepare_args "${FLY_ARGS[@]}")
quoted_prepare=$(printf ' %q' "${PREPARE_ARGS[@]}")

# shellcheck disable=SC2086
prepare_job=$(sbatch --parsable ${SBATCH_ARGS:-} \
  --job-name=vdtm-prepare --output="$(dirname "$OUT")/slurm_logs/prepare.log" \
  --wrap "$(printf '%q' "$VDTM_BIN") prepare $(printf '%q' "$PROJECT")$quoted_prepare")
# shellcheck disable=SC2086
array_job=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:$prepare_job" --array="0-$((SHARDS - 1))" \
  --job-name=vdtm-shards --output="$(dirname "$OUT")/slurm_logs/shard_%a.log" \
  --wrap "$(printf '%q' "$VDTM_BIN") flyaround $(printf '%q' "$PROJECT") -o $(printf '%q' "$OUT") --shard \${SLURM_ARRAY_TASK_ID}/$SHARDS --no-encode -q$quoted_args")
# shellcheck disable=SC2086
encode_job=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:$array_job" \
  --job-name=vdtm-encode --output="$(dirname "$OUT")/slurm_logs/encode.log" \
  --wrap "$(printf '%q' "$VDTM_BIN") flyaround $(printf '%q' "$PROJECT") -o $(printf '%q' "$OUT")$quoted_args")
echo "$SCRIPT_NAME: submitted the preparation as job $prepare_job, shards as job $array_job and the encode as job $encode_job"
