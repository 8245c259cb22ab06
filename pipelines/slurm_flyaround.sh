#!/usr/bin/env bash
# A fly-around on a Slurm cluster: one job prepares the photos (`vdtm prepare`) into a cache on
# the shared file system, a job array depending on it renders the shards, a dependent job encodes.
#
#   pipelines/slurm_flyaround.sh PROJECT OUT.mp4 [--shards N] [--cache DIR] [--wait] [--poll S]
#       [-- FLYAROUND_OPTIONS...]
#   pipelines/slurm_flyaround.sh --status OUT.mp4
#
# Submit from a folder that PROJECT, OUT's folder, the cache and vdtm share with the compute nodes
# at the same paths (the jobs start there; relative paths in FLYAROUND_OPTIONS are resolved there).
# Extra sbatch options go in $SBATCH_ARGS (e.g. "--partition=cpu --account=proj --time=02:00:00").
# --cache defaults to OUT_sources beside OUT; frames go to OUT_frames, job logs and ids to
# OUT_slurm_logs. A failed job cancels the jobs after it (the encode never runs on missing
# frames). --wait waits for all jobs (polling every --poll S seconds, default 10) and reports like
# --status: each job's state, exit code and run time, and the log of every failed one; exit 0
# when the video is encoded, 1 when a job failed, 3 (--status only) while jobs still run.
# Re-submitting after a failure keeps the frames that were finished.
set -euo pipefail
SCRIPT_NAME=slurm_flyaround
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }

# The states of the jobs in LOGS/jobs, one line per job or array task: NAME TASK STATE EXIT RUNTIME.
# scontrol knows a job until MinJobAge after its end; sacct (where accounting runs) after that.
job_states() {
  local name id
  while read -r name id; do
    if out=$(scontrol show job -o "$id" 2>/dev/null) && [ -n "$out" ]; then
      while read -r line; do
        local task state exit runtime
        task=$(grep -o 'ArrayTaskId=[^ ]*' <<<"$line" | cut -d= -f2 || true)
        state=$(grep -o 'JobState=[^ ]*' <<<"$line" | cut -d= -f2)
        exit=$(grep -o ' ExitCode=[^ ]*' <<<"$line" | cut -d= -f2)
        runtime=$(grep -o 'RunTime=[^ ]*' <<<"$line" | cut -d= -f2)
        echo "$name ${task:--} $state $exit $runtime"
      done <<<"$out" | sort -k2,2n
    elif out=$(sacct -n -X -P -j "$id" -o JobID,State,ExitCode,Elapsed 2>/dev/null) && [ -n "$out" ]; then
      while IFS='|' read -r jobid state exit runtime; do
        local task=-
        [[ "$jobid" == *_* ]] && task=${jobid#*_}
        echo "$name $task ${state%% *} $exit $runtime"
      done <<<"$out" | sort -k2,2n
    else
      echo "$name - UNKNOWN - -"
    fi
  done < <(awk '{print $1, $2}' "$LOGS/jobs")
}

# Prints the jobs' states; returns 3 while some are still pending or running, else 0 when all
# completed, or 1 after naming each job that failed or was cancelled, with its log.
report() {
  local states failed=0 running=0
  states=$(job_states)
  echo "$SCRIPT_NAME: jobs of $OUT (logs in $LOGS):"
  printf '  %-8s %-6s %-12s %-6s %s\n' job task state exit run_time
  while read -r name task state exit runtime; do
    printf '  %-8s %-6s %-12s %-6s %s\n' "$name" "$task" "$state" "$exit" "$runtime"
    case "$state" in
      COMPLETED) ;;
      PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED|REQUEUED|RESIZING|REQUEUE_HOLD|REQUEUE_FED) running=1 ;;
      *) failed=1 ;;
    esac
  done <<<"$states"
  if [ $running -eq 1 ]; then
    echo "$SCRIPT_NAME: jobs are still pending or running"
    return 3
  fi
  if [ $failed -eq 1 ]; then
    while read -r name task state exit runtime; do
      [ "$state" = COMPLETED ] && continue
      local log="$LOGS/$name.log" label=$name
      if [ "$name" = shard ]; then log="$LOGS/shard_$task.log" label="shard $task"; fi
      if [ "$state" = CANCELLED ] && [ ! -s "$log" ]; then
        echo "$SCRIPT_NAME: $label did not run (cancelled: a job it depends on failed, or scancel)" >&2
        continue
      fi
      echo "$SCRIPT_NAME: error: $label $state (exit $exit); log: $log" >&2
      [ -f "$log" ] && tail -n 20 "$log" | sed 's/^/    /' >&2
    done <<<"$states"
    echo "$SCRIPT_NAME: re-submit the same command to resume (finished frames are kept)" >&2
    return 1
  fi
  echo "$SCRIPT_NAME: done: $OUT"
}

if [ "${1:-}" = "--status" ]; then
  [ $# -eq 2 ] || usage
  OUT=$(realpath -m "$2")
  LOGS="${OUT%.*}_slurm_logs"
  [ -f "$LOGS/jobs" ] || die "$LOGS/jobs not found: nothing was submitted for $OUT"
  set +e
  report
  exit $?
fi

[ $# -ge 2 ] || usage
PROJECT=$(realpath "$1") || die "$1: project not found"
OUT=$(realpath -m "$2")
shift 2
SHARDS=16 CACHE="" WAIT=0 POLL=10
FLY_ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) SHARDS=$2; shift 2 ;;
    --cache) CACHE=$(realpath -m "$2"); shift 2 ;;
    --wait) WAIT=1; shift ;;
    --poll) POLL=$2; shift 2 ;;
    --) shift; FLY_ARGS=("$@"); break ;;
    -h|--help) usage ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ "$SHARDS" =~ ^[1-9][0-9]*$ ]] || die "--shards must be a positive integer, got '$SHARDS'"
[[ "$POLL" =~ ^[0-9]+(\.[0-9]+)?$ ]] || die "--poll must be a number of seconds, got '$POLL'"
command -v sbatch >/dev/null || die "sbatch not found: run this on a Slurm submit node"
VDTM_BIN=$(realpath "$(vdtm_binary)")
LOGS="${OUT%.*}_slurm_logs"
mkdir -p "$LOGS"
[ -n "$CACHE" ] || CACHE="${OUT%.*}_sources"
FLY_ARGS+=(--cache "$CACHE")
quoted_args=$(printf ' %q' ${FLY_ARGS[@]+"${FLY_ARGS[@]}"})
mapfile -t PREPARE_ARGS < <(prepare_args "${FLY_ARGS[@]}")
quoted_prepare=$(printf ' %q' "${PREPARE_ARGS[@]}")
fly="$(printf '%q' "$VDTM_BIN") flyaround $(printf '%q' "$PROJECT") -o $(printf '%q' "$OUT")"
# A re-submission writes fresh logs: a shard's old log must not be mistaken for its new one.
rm -f "$LOGS"/prepare.log "$LOGS"/shard_*.log "$LOGS"/encode.log

# Without --kill-on-invalid-dep a job whose dependency failed stays pending for ever.
# shellcheck disable=SC2086
prepare_job=$(sbatch --parsable ${SBATCH_ARGS:-} \
  --job-name=vdtm-prepare --output="$LOGS/prepare.log" \
  --wrap "$(printf '%q' "$VDTM_BIN") prepare $(printf '%q' "$PROJECT")$quoted_prepare")
# shellcheck disable=SC2086
array_job=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:$prepare_job" --kill-on-invalid-dep=yes \
  --array="0-$((SHARDS - 1))" --job-name=vdtm-shards --output="$LOGS/shard_%a.log" \
  --wrap "$fly --shard \${SLURM_ARRAY_TASK_ID}/$SHARDS --no-encode$quoted_args")
# shellcheck disable=SC2086
encode_job=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:$array_job" --kill-on-invalid-dep=yes \
  --job-name=vdtm-encode --output="$LOGS/encode.log" \
  --wrap "$fly$quoted_args")
printf 'prepare %s\nshard %s %s\nencode %s\n' "$prepare_job" "$array_job" "$SHARDS" "$encode_job" >"$LOGS/jobs"
echo "$SCRIPT_NAME: submitted the preparation as job $prepare_job, shards as job $array_job and the encode as job $encode_job"
[ $WAIT -eq 1 ] || { echo "$SCRIPT_NAME: follow with: $0 --status $(printf '%q' "$OUT")"; exit 0; }

set +e
while :; do
  report >/dev/null 2>&1
  [ $? -eq 3 ] || break
  sleep "$POLL"
done
report
