#!/usr/bin/env bash
# A fly-around rendered in N shards with GNU parallel, locally or over ssh hosts, then encoded
# once. Each shard is `vdtm flyaround --shard I/N --no-encode`; frames carry the same names
# whichever shard renders them, so the result is byte-identical to a single-process render.
#
#   pipelines/render_sharded.sh PROJECT OUT.mp4 [--shards N] [--jobs J] [--sshlogin LOGINS]
#       [--cache DIR] [-- FLYAROUND_OPTIONS...]
#
# --sshlogin takes GNU parallel's list (e.g. "8/host1,8/host2,:"); the hosts must see PROJECT
# and OUT's folder at the same paths (a shared file system) and have vdtm at the same path.
# The photos are prepared once (`vdtm prepare`) into --cache (default OUT_sources beside OUT),
# which every shard reads; preparation options in FLYAROUND_OPTIONS go to prepare too.
set -euo pipefail
SCRIPT_NAME=render_sharded
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

usage() { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 2 ] || usage
PROJECT=$(realpath "$1") || die "$1: project not found"
OUT=$(realpath -m "$2")
shift 2
SHARDS=$(nproc) JOBS="" SSHLOGIN="" CACHE=""
FLY_ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) SHARDS=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --sshlogin) SSHLOGIN=$2; shift 2 ;;
    --cache) CACHE=$(realpath -m "$2"); shift 2 ;;
    --) shift; FLY_ARGS=("$@"); break ;;
    -h|--help) usage ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ "$SHARDS" =~ ^[1-9][0-9]*$ ]] || die "--shards must be a positive integer, got '$SHARDS'"
command -v parallel >/dev/null || die "GNU parallel not found (cmake/setup.sh installs it)"
VDTM_BIN=$(realpath "$(vdtm_binary)")
mkdir -p "$(dirname "$OUT")"

[ -n "$CACHE" ] || CACHE="${OUT%.*}_sources"
FLY_ARGS+=(--cache "$CACHE")
start=$(date +%s)
mapfile -t PREPARE_ARGS < <(prepare_args "${FLY_ARGS[@]}")
"$VDTM_BIN" prepare "$PROJECT" "${PREPARE_ARGS[@]}" >/dev/null || die "preparing the photos failed"
echo "$SCRIPT_NAME: photos prepared into $CACHE in $(( $(date +%s) - start )) s"

parallel_args=(--halt now,fail=1 --line-buffer -j "${JOBS:-$SHARDS}")
[ -n "$SSHLOGIN" ] && parallel_args+=(--sshlogin "$SSHLOGIN" --workdir "$PWD")
# Each shard uses one core's worth of threads when several run on one machine.
start=$(date +%s)
parallel "${parallel_args[@]}" \
  "$VDTM_BIN" flyaround "$PROJECT" -o "$OUT" --shard "{}/$SHARDS" --no-encode -q \
  ${FLY_ARGS[@]+"${FLY_ARGS[@]}"} ::: $(seq 0 $((SHARDS - 1))) \
  || die "a shard failed; re-run to resume (finished frames are kept)"
echo "$SCRIPT_NAME: $SHARDS shards rendered in $(( $(date +%s) - start )) s"
# Every frame now exists: this run skips them all and encodes.
"$VDTM_BIN" flyaround "$PROJECT" -o "$OUT" ${FLY_ARGS[@]+"${FLY_ARGS[@]}"}
